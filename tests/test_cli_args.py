"""The command line takes a value that starts with a minus sign wherever an option
expects one (``--fixture-pose -40,25,-28``), as it takes ``--fixture-pose=-40,25,-28``."""

from __future__ import annotations

import argparse
from collections.abc import Iterator

import pytest

from app.cli import _parser
from tests.support import run_main

#: A value argparse alone reads as an unknown option (it is no negative number).
VALUE = "-40,25,-28"


def _commands(
    parser: argparse.ArgumentParser, path: tuple[str, ...] = ()
) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """Every (sub)command's words and parser, leaves only."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
    for action in subs:
        for name, child in action.choices.items():
            yield from _commands(child, (*path, name))


def _string_options() -> list[tuple[tuple[str, ...], list[str], argparse.Action]]:
    """Every option that takes one free-text value, with the words its command needs."""
    found = []
    for path, parser in _commands(_parser()):
        needed = [a for a in parser._actions if a.required]
        for action in parser._actions:
            takes_text = action.type in (None, str) and not action.choices
            if action.option_strings and action.nargs in (None, 1) and takes_text:
                fill = []
                for other in needed:
                    if other is action:
                        continue
                    value = str(next(iter(other.choices))) if other.choices else "x"
                    fill += [other.option_strings[0], value] if other.option_strings else [value]
                found.append((path, fill, action))
    return found


def test_the_walk_finds_the_options():
    names = {a.option_strings[-1] for _, _, a in _string_options()}
    assert {"--fixture-pose", "--fixture-poses", "--out", "--task", "--heatmap"} <= names


OPTIONS = _string_options()


@pytest.mark.parametrize(
    ("path", "fill", "action"),
    OPTIONS,
    ids=[f"{' '.join(path)} {action.option_strings[-1]}" for path, _, action in OPTIONS],
)
def test_every_option_takes_a_value_that_starts_with_a_minus_sign(path, fill, action):
    for option in action.option_strings:
        args = _parser().parse_args([*path, *fill, option, VALUE])
        got = getattr(args, action.dest)
        assert got == ([VALUE] if isinstance(action, argparse._AppendAction) else VALUE)


def test_execute_reads_a_negative_fixture_pose_as_the_pose():
    args = _parser().parse_args(["execute", "--model", "m.npz", "--fixture-pose", VALUE])
    assert (args.fixture_pose, args.model) == (VALUE, "m.npz")
    spelled = _parser().parse_args(["execute", "--model", "m.npz", f"--fixture-pose={VALUE}"])
    assert spelled.fixture_pose == VALUE


def test_options_and_numbers_are_read_as_before():
    words = ["sweep", "--model", "m", "--seed", "-3", "--fixed", "shift_mm=-2", "--json"]
    args = _parser().parse_args(words)
    assert (args.seed, args.fixed, args.json) == (-3, ["shift_mm=-2"], True)
    # an option where a value is expected is still that option: argparse says so
    with pytest.raises(SystemExit):
        _parser().parse_args(["execute", "--model", "--json"])


def test_a_bad_negative_pose_is_judged_by_the_command_not_the_parser(tmp_path):
    code, _, err = run_main(
        "execute", "--model", str(tmp_path / "none.npz"), "--fixture-pose", VALUE
    )
    assert code == 2 and "unrecognized arguments" not in err and "expected one" not in err
