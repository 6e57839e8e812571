"""Skill files: one ``.npz`` with the per-step arrays and a ``header`` entry holding a JSON
string (the format is ``docs/skills.md``). :func:`export_skill` makes a skill of a learned
model at a jack pose; :func:`skill_to_bytes` / :func:`skill_from_bytes` write and read it,
refusing a file that is not a skill, of another format version or with bad arrays.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import time
import zipfile
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from learning import LearnedModel
from sim.cell.core import Cell
from sim.cell.kinematics import mat_to_quat
from sim.control.admittance import AdmittanceConfig
from sim.errors import InvalidParameter
from sim.evaluation.config import EvaluationConfig
from sim.execution.skill import Skill, skill_from_reference
from sim.experiments.generalise import reference_for_cell

__all__ = [
    "FORMAT",
    "VERSION",
    "InvalidSkill",
    "export_skill",
    "load_skill",
    "save_skill",
    "skill_config",
    "skill_from_bytes",
    "skill_to_bytes",
]

FORMAT = "lfd-studio-skill"
VERSION = 1
_ARRAYS = ("t", "position", "position_cov", "orientation", "force", "force_cov", "stiffness")
#: The flange sits this far along link 7's z axis (the Panda's and the FR3's link 8) [m].
_FLANGE = 0.107


class InvalidSkill(InvalidParameter):
    """A skill file that cannot be read or fails its checks (the message says which)."""


def _tool_offset(cell: Cell) -> tuple[np.ndarray, np.ndarray]:
    """The TCP in the flange frame of the cell's arm: translation (3,) [m], quat wxyz."""
    m, d = cell.model, cell.data
    mujoco.mj_forward(m, d)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "panda0_link7")
    r7 = d.xmat[body].reshape(3, 3)
    p = r7.T @ (d.site_xpos[cell.tcp_site] - d.xpos[body]) - np.array([0.0, 0.0, _FLANGE])
    return p, mat_to_quat(r7.T @ d.site_xmat[cell.tcp_site].reshape(3, 3))


def export_skill(
    model: LearnedModel,
    cell: Cell,
    evaluation: EvaluationConfig | None = None,
    admittance: AdmittanceConfig | None = None,
    provenance: dict[str, Any] | None = None,
) -> Skill:
    """The skill of ``model`` at the cell's jack pose: the reference the cell executes
    there (:func:`reference_for_cell`), its stiffness schedule and the header."""
    reference = reference_for_cell(model, cell)
    ev = evaluation or EvaluationConfig()
    frame = cell.jack_frame()
    tool_p, tool_q = _tool_offset(cell)
    g, ok = cell.geometry, cell.task.success
    return skill_from_reference(
        reference,
        jack_origin=frame.origin,
        jack_yaw=cell.fixture_pose.yaw,
        tool_translation=tool_p,
        tool_quat=tool_q,
        task=cell.task.name,
        admittance=admittance or AdmittanceConfig(),
        limits={
            "force_limit_n": ev.force_limit,
            "amplitude_limit_mm": ev.amplitude_limit * 1e3,
            "amplitude_band_mm": None if ev.amplitude_band is None else ev.amplitude_band * 1e3,
        },
        play=g.play,
        success={
            "depth_m": g.depth,
            "depth_tolerance_m": ok.depth_tolerance,
            "lateral_tolerance_m": ok.lateral_tolerance,
        },
        provenance={
            "fixture_pose": cell.fixture_pose.as_mm_deg(),
            "exported": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "model": {"frames": list(model.frame_names), "task": model.assembly_task},
            **(provenance or {}),
        },
    )


def skill_config(skill: Skill) -> EvaluationConfig:
    """The evaluation config of the skill's limits (unresolved, as the executor takes it)."""
    return EvaluationConfig.with_limits(**skill.limits)  # type: ignore[arg-type]


def _header(skill: Skill) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "task": skill.task,
        "frames": {
            "base": "cell base frame: robot base at the origin, table top z = 0, +z up",
            "jack": "origin at the mouth centre, x across the opening, y along the slide",
            "tcp": "the part's tip; orientation wxyz in the base frame",
        },
        "units": {"length": "m", "time": "s", "force": "N", "stiffness": "N/m, N m/rad"},
        "rate_hz": skill.rate,
        "steps": int(skill.t.shape[0]),
        "jack": {"origin_m": skill.jack_origin.tolist(), "yaw_rad": skill.jack_yaw},
        "tool_offset": {
            "translation_m": skill.tool_translation.tolist(),
            "quat_wxyz": skill.tool_quat.tolist(),
        },
        "track_orientation": skill.track_orientation,
        "admittance": {
            k: list(v) if isinstance(v, tuple) else v
            for k, v in dataclasses.asdict(skill.admittance).items()
        },
        "limits": skill.limits,
        "play_m": skill.play,
        "success": skill.success,
        "provenance": skill.provenance,
    }


def skill_to_bytes(skill: Skill) -> bytes:
    """The skill as ``.npz`` bytes (no pickles): the arrays of ``_ARRAYS`` plus ``header``."""
    buf = io.BytesIO()
    arrays = {name: getattr(skill, name) for name in _ARRAYS}
    np.savez_compressed(buf, header=np.array(json.dumps(_header(skill))), **arrays)
    return buf.getvalue()


def _need(header: dict[str, Any], key: str, kind: type | tuple[type, ...]) -> Any:
    if key not in header or not isinstance(header[key], kind):
        raise InvalidSkill(f"skill header needs {key!r} ({kind}), got {header.get(key)!r}")
    return header[key]


def _from_header(header: dict[str, Any], arrays: dict[str, np.ndarray]) -> Skill:
    if header.get("format") != FORMAT:
        raise InvalidSkill(f"not a skill file: header format is {header.get('format')!r}")
    if header.get("version") != VERSION:
        raise InvalidSkill(
            f"skill format version {header.get('version')!r} is not supported (this studio "
            f"reads version {VERSION}); export it again"
        )
    jack, tool = _need(header, "jack", dict), _need(header, "tool_offset", dict)
    adm = _need(header, "admittance", dict)
    try:
        fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in adm.items()}
        admittance = AdmittanceConfig(**fields)
        rate = float(_need(header, "rate_hz", (int, float)))
        if not math.isfinite(rate) or rate <= 0:
            raise InvalidSkill(f"skill rate_hz must be positive, got {rate}")
        skill = Skill(
            **arrays,
            task=str(_need(header, "task", str)),
            rate=rate,
            jack_origin=np.asarray(jack.get("origin_m"), dtype=np.float64),
            jack_yaw=float(jack.get("yaw_rad")),  # type: ignore[arg-type]
            tool_translation=np.asarray(tool.get("translation_m"), dtype=np.float64),
            tool_quat=np.asarray(tool.get("quat_wxyz"), dtype=np.float64),
            admittance=admittance,
            limits=dict(_need(header, "limits", dict)),
            play=float(_need(header, "play_m", (int, float))),
            success=dict(_need(header, "success", dict)),
            track_orientation=bool(_need(header, "track_orientation", bool)),
            provenance=dict(header.get("provenance") or {}),
        )
        skill_config(skill)  # the limits are within the stop's ranges
    except InvalidSkill:
        raise
    except (InvalidParameter, TypeError, ValueError) as exc:
        raise InvalidSkill(f"bad skill file: {exc}") from exc
    return skill


def skill_from_bytes(data: bytes, *, source: str = "skill") -> Skill:
    """Inverse of :func:`skill_to_bytes`.

    Raises:
        InvalidSkill: not an ``.npz``, no header, a missing array or a check that fails;
            the message says which.
    """
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            if "header" not in z.files:
                raise InvalidSkill(f"{source} has no 'header' entry; is it a skill file?")
            missing = [n for n in _ARRAYS if n not in z.files]
            if missing:
                raise InvalidSkill(f"{source} lacks the arrays {missing}")
            arrays = {n: np.asarray(z[n], dtype=np.float64) for n in _ARRAYS}
            header = json.loads(str(z["header"]))
    except InvalidSkill:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise InvalidSkill(f"{source} is not a readable skill .npz file: {exc}") from exc
    if not isinstance(header, dict):
        raise InvalidSkill(f"{source} header is not a JSON object")
    try:
        return _from_header(header, arrays)
    except InvalidSkill as exc:
        raise InvalidSkill(f"{source}: {exc}") from None


def save_skill(skill: Skill, path: str | Path) -> Path:
    """Write the skill to ``path`` (``.npz``); returns the path."""
    path = Path(path)
    if path.suffix != ".npz":
        raise InvalidParameter(f"a skill file is .npz, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(skill_to_bytes(skill))
    return path


def load_skill(path: str | Path) -> Skill:
    """Read a skill file. Raises :class:`InvalidSkill` (no file, or a bad one)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidSkill(f"no skill file at {path}; `lfd-studio skill export` writes one")
    return skill_from_bytes(path.read_bytes(), source=str(path))
