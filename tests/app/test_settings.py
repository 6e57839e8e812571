"""One :class:`~app.settings.Settings` reads every ``LFD_STUDIO_*`` variable and checks its
rules where it is built: no way to build the studio starts off loopback without a token."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from app.server import create_app
from app.settings import (
    DATA_ENV,
    MAX_STORE_ENV,
    RAY_ADDRESS_ENV,
    SAMPLE_ENV,
    TOKEN_ENV,
    VARIABLES,
    Settings,
    SettingsError,
)

ROOT = Path(__file__).resolve().parents[2]
NAMES = {v.name for v in VARIABLES}


@pytest.fixture
def clean_env(monkeypatch, tmp_path):
    """No ``LFD_STUDIO_*`` variable set, the working directory a fresh folder."""
    for name in NAMES:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.chdir(tmp_path)
    return monkeypatch


def test_create_app_off_loopback_without_a_token_refuses_in_one_line(clean_env, tmp_path):
    with pytest.raises(SettingsError) as refused:
        create_app(Settings(host="0.0.0.0"))
    message = str(refused.value)
    assert "\n" not in message
    assert "0.0.0.0" in message and "needs a token" in message
    assert "--token" in message and TOKEN_ENV in message
    assert not (tmp_path / "studio-data").exists()  # refused before anything is touched


def test_the_token_comes_from_the_environment_too(clean_env):
    clean_env.setenv(TOKEN_ENV, "s3cret")
    settings = Settings(host="0.0.0.0")
    assert settings.token == "s3cret"
    assert create_app(settings).title == "LfD Studio"
    assert Settings(host="0.0.0.0", token="given").token == "given"  # an argument wins
    clean_env.setenv(TOKEN_ENV, "")
    with pytest.raises(SettingsError, match="needs a token"):
        Settings(host="192.0.2.1")
    assert Settings().token is None  # loopback needs none


def test_every_variable_is_read_by_settings(clean_env, tmp_path):
    plain = Settings()
    assert plain.data_dir == tmp_path / "studio-data"
    assert (plain.sample, plain.max_store_mb, plain.ray_address) == (True, None, None)
    clean_env.setenv(DATA_ENV, str(tmp_path / "elsewhere"))
    clean_env.setenv(SAMPLE_ENV, "0")
    clean_env.setenv(MAX_STORE_ENV, "2.5")
    clean_env.setenv(RAY_ADDRESS_ENV, "auto")
    read = Settings()
    assert read.data_dir == tmp_path / "elsewhere"
    assert read.sample is False
    assert (read.max_store_mb, read.max_store_bytes) == (2.5, 2_500_000)
    assert read.ray_address == "auto"


@pytest.mark.parametrize(
    ("kwargs", "env", "words"),
    [
        ({"port": 70000}, {}, "port (--port) must be within [0, 65535], got 70000"),
        ({"viser_port": -1}, {}, "viser_port (--viser-port) must be within [0, 65535]"),
        ({"port": 9000, "viser_port": 9000}, {}, "must differ"),
        ({"max_store_mb": 0.0}, {}, "positive number of megabytes"),
        ({}, {MAX_STORE_ENV: "lots"}, f"{MAX_STORE_ENV} must be a positive number"),
        ({}, {MAX_STORE_ENV: "nan"}, "positive number"),
    ],
)
def test_the_other_rules_are_checked_where_settings_are_built(clean_env, kwargs, env, words):
    for name, value in env.items():
        clean_env.setenv(name, value)
    with pytest.raises(SettingsError) as refused:
        Settings(**kwargs)
    assert words in str(refused.value) and "\n" not in str(refused.value)


def test_both_servers_on_port_zero_or_without_the_view_are_fine(clean_env):
    assert Settings(port=0, viser_port=0).port == 0
    assert Settings(port=9000, viser_port=9000, viser=False).viser is False


def _sources() -> list[Path]:
    return [p for pkg in ("app", "sim", "learning") for p in sorted((ROOT / pkg).rglob("*.py"))]


def test_only_the_settings_module_names_a_variable():
    """Every ``LFD_STUDIO_*`` name the code mentions is in the table, and only
    ``app/settings.py`` holds one as a value (the others import its constants)."""
    mentioned: set[str] = set()
    held_elsewhere: list[str] = []
    for path in _sources():
        text = path.read_text()
        mentioned.update(re.findall(r"LFD_STUDIO_[A-Z_]+", text))
        if path == ROOT / "app" / "settings.py":
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                if re.fullmatch(r"LFD_STUDIO_[A-Z_]+", node.value):
                    held_elsewhere.append(f"{path.relative_to(ROOT)}: {node.value}")
    assert mentioned <= NAMES, sorted(mentioned - NAMES)
    assert held_elsewhere == []


def _markdown_table() -> str:
    rows = [f"| `{v.name}` | {v.default} | {v.meaning} | {v.rule} |" for v in VARIABLES]
    return "\n".join(["| variable | default | meaning | rule |", "|---|---|---|---|", *rows])


def test_the_docs_list_every_variable_in_one_table():
    assert _markdown_table() in (ROOT / "docs" / "settings.md").read_text()
