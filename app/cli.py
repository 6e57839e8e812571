"""The ``lfd-studio`` command line.

Every subcommand lives in its own module under :mod:`app.commands` and is
imported only when it runs, so ``lfd-studio --help`` stays fast. Each handler
takes the parsed :class:`argparse.Namespace` and returns an exit code.
Errors from our packages (``ValueError`` subclasses with a readable message)
become one line on stderr and exit code 2. An option that takes a value takes the
next word whatever it starts with (``--fixture-pose -40,25,-28``, as
``--fixture-pose=-40,25,-28``): :class:`_Parser`.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import Any


def _takes_one_value(action: argparse.Action) -> bool:
    """Whether ``action`` is an option that takes exactly one value (``--out DIR``)."""
    return bool(action.option_strings) and action.nargs in (None, 1)


def _join_values(parser: argparse.ArgumentParser, words: list[str]) -> list[str]:
    """``words`` with each value-taking option of ``parser`` joined to the word after it
    when that word starts with a minus sign (``--pose``, ``-40,25`` -> ``--pose=-40,25``),
    so argparse does not read the value as an unknown option. Stops at ``--`` and at a
    subcommand, whose own parser joins its words."""
    options = parser._option_string_actions  # argparse has no public view of these
    commands: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            commands.update(action.choices)
    out: list[str] = []
    i = 0
    while i < len(words):
        word = words[i]
        if word == "--" or word in commands:
            return out + words[i:]
        after = words[i + 1] if i + 1 < len(words) else None
        action = options.get(word)
        if action is not None and _takes_one_value(action) and after and after[0] == "-":
            if after not in options and after != "--":
                out.append(f"{word}={after}")
                i += 2
                continue
        out.append(word)
        i += 1
    return out


class _Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` (and, through ``add_subparsers``, every
    subcommand's) whose value-taking options take a value that starts with a minus sign
    (:func:`_join_values`)."""

    def parse_known_args(  # pyright: ignore[reportIncompatibleMethodOverride]
        self, args: Sequence[str] | None = None, namespace: Any = None
    ) -> tuple[argparse.Namespace, list[str]]:
        words = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(_join_values(self, words), namespace)


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")


_TASKS = "rj45, usb_a, peg_round_8, peg_round_12, peg_rect_12"


def _add_task(p: argparse.ArgumentParser, default: str = "rj45") -> None:
    p.add_argument(
        "--task",
        default=None,
        metavar="NAME|FILE.toml",
        help=f"assembly task: {_TASKS}, or a TOML file (default: {default})",
    )


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="lfd-studio",
        description="LfD Studio: teach, learn and execute an insertion (RJ45, USB-A, pegs, "
        "or a task of your own) by demonstration.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("run", help="headless scripted insertion in the cell, then `bench sim`")
    _add_json(p)
    p.set_defaults(handler="app.commands.run")

    p = sub.add_parser("serve", help="the studio: REST API, live simulation and 3D view")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--viser-port", type=int, default=8080)
    p.add_argument(
        "--data", default=None, help="store folder (default ./studio-data or LFD_STUDIO_DATA)"
    )
    p.add_argument(
        "--lite", action="store_true", help="light rendering: no shadows, no environment map"
    )
    p.add_argument("--token", default=None, help="bearer token (or LFD_STUDIO_TOKEN)")
    p.set_defaults(handler="app.commands.serve")

    demo = sub.add_parser("demo", help="demonstrations").add_subparsers(
        dest="demo_command", metavar="ACTION", required=True
    )
    p = demo.add_parser("synth", help="synthesise scripted human-like demonstrations")
    p.add_argument("--count", type=int, default=6)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rate", type=float, default=100.0, help="recording rate [Hz], 50 to 1000")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--fixture-poses",
        default=None,
        help='jack poses "x_mm,y_mm,yaw_deg;..." (offsets, +-60 mm, +-30 deg), cycled',
    )
    p.add_argument("--random-poses", type=int, default=None, help="N seeded random jack poses")
    p.add_argument("--random-range-mm", type=float, default=30.0, help="random x/y half-range")
    p.add_argument("--random-range-deg", type=float, default=15.0, help="random yaw half-range")
    _add_task(p)
    _add_json(p)
    p.set_defaults(handler="app.commands.demo")

    p = demo.add_parser(
        "export", help="a folder of demonstrations as a LeRobot / robomimic dataset, CSV or NPZ"
    )
    p.add_argument("--demos", required=True, help="folder of .npz files (as `demo synth` writes)")
    p.add_argument("--format", required=True, choices=("lerobot", "robomimic", "csv", "npz"))
    p.add_argument("--out", required=True, help="new folder (robomimic: new .hdf5 file)")
    p.add_argument("--fps", type=int, default=None, help="lerobot: frame rate to resample to")
    _add_json(p)
    p.set_defaults(handler="app.commands.demo_files")
    p = demo.add_parser("import", help="a LeRobot / robomimic dataset as a folder `learn` reads")
    p.add_argument("src", help="LeRobot dataset folder or robomimic .hdf5 file")
    p.add_argument("--format", required=True, choices=("lerobot", "robomimic"))
    p.add_argument("--out", required=True, help="new folder for demo_000.npz, ... and index.json")
    _add_json(p)
    p.set_defaults(handler="app.commands.demo_files")

    p = sub.add_parser("learn", help="SMMD-DTW alignment + GMM/GMR reference from demonstrations")
    p.add_argument("--demos", required=True, help="folder written by `demo synth`")
    p.add_argument("--clusters", type=int, default=10)
    p.add_argument("--components", type=int, default=12)
    p.add_argument(
        "--task-frames",
        choices=("auto", "on", "off"),
        default="auto",
        help="task-parameterised GMM over the jack (and start) frames: on, off, or auto "
        "(on when the demonstrations were taught at more than one jack pose)",
    )
    p.add_argument("--out", required=True, help="model file (.npz)")
    _add_json(p)
    p.set_defaults(handler="app.commands.learn")

    p = sub.add_parser("execute", help="execute a learned model with admittance control")
    p.add_argument("--model", required=True)
    p.add_argument("--vibration-hz", type=float, default=None)
    p.add_argument("--amplitude-mm", type=float, default=None)
    p.add_argument("--shift-mm", type=float, default=None)
    p.add_argument("--no-admittance", action="store_true")
    p.add_argument(
        "--force-unsafe", action="store_true", help="execute even if the dry run refuses"
    )
    p.add_argument(
        "--fixture-pose",
        default=None,
        help='jack pose "x_mm,y_mm,yaw_deg" (offsets, +-60 mm, +-30 deg); default: default pose',
    )
    p.add_argument("--force-limit-n", type=float, default=None, help="stop above [N] (25)")
    p.add_argument(
        "--amplitude-limit-mm", type=float, default=None, help="never stop at or below (1.0)"
    )
    p.add_argument(
        "--amplitude-band-mm",
        type=float,
        default=None,
        help="resolution band above the limit: always stop at limit + band (default: the play)",
    )
    _add_task(p, "the model's")
    _add_json(p)
    p.set_defaults(handler="app.commands.execute")

    skill = sub.add_parser("skill", help="skill files for a robot").add_subparsers(
        dest="skill_command", metavar="ACTION", required=True
    )
    p = skill.add_parser("export", help="a model at a jack pose as a skill file (.npz)")
    p.add_argument("--model", required=True)
    p.add_argument("--fixture-pose", default=None, help='"x_mm,y_mm,yaw_deg" (default pose)')
    p.add_argument("--out", required=True, help="skill file to write (.npz)")
    p.add_argument("--force-limit-n", type=float, default=None, help="stop above [N] (25)")
    p.add_argument("--amplitude-limit-mm", type=float, default=None, help="(1.0)")
    p.add_argument("--amplitude-band-mm", type=float, default=None, help="(the play)")
    _add_task(p, "the model's")
    _add_json(p)
    p.set_defaults(handler="app.commands.skill")

    p = sub.add_parser("deploy", help="execute a skill file on a Franka through franky")
    p.add_argument("--skill", required=True, help="skill file (.npz)")
    p.add_argument("--robot", required=True, help="the robot's host name or address")
    p.add_argument(
        "--jack-pose", required=True, help='"X,Y,Z,YAW": the jack\'s mouth in the base [mm, deg]'
    )
    p.add_argument("--dry-run", action="store_true", help="only move to the approach pose")
    p.add_argument("--period-ms", type=float, default=1.0, help="outer loop period (1 ms)")
    p.add_argument("--data", default=None, help="store folder to record the run in")
    p.add_argument("--session", default="robot", help="store session of the run (robot)")
    _add_json(p)
    p.set_defaults(handler="app.commands.deploy")

    exp = sub.add_parser("experiment", help="the paper's experiments").add_subparsers(
        dest="experiment_command", metavar="NAME", required=True
    )
    p = exp.add_parser("vibration", help="Table 1: insertion under fixture vibration")
    p.add_argument("--freqs", type=float, nargs="+", default=[0.5, 1.0, 1.5])
    p.add_argument(
        "--frequencies",
        default=None,
        help="comma-separated frequencies [Hz] (replaces --freqs), e.g. 0.25,0.5,1,2,3",
    )
    p.add_argument("--trials", type=int, default=4, help="trials per frequency (seeded phases)")
    p.add_argument("--amplitude-mm", type=float, default=1.0)
    p.add_argument("--model", default=None)
    _add_task(p, "the model's, or rj45")
    p.add_argument("--out", required=True)
    _add_json(p)
    p.set_defaults(handler="app.commands.experiment")
    p = exp.add_parser("disturbance", help="labelled sweep of disturbance classification")
    p.add_argument("--model", default=None)
    _add_task(p, "the model's, or rj45")
    _add_json(p)
    p.set_defaults(handler="app.commands.experiment")
    p = exp.add_parser("generalise", help="TP vs plain model at new jack poses")
    p.add_argument("--demos", type=int, default=6, help="scripted demonstrations (>= 2)")
    p.add_argument("--taught-poses", type=int, default=3, help="jack poses they are taught at")
    p.add_argument("--range-mm", type=float, default=30.0, help="taught x/y half-range [mm]")
    p.add_argument("--range-deg", type=float, default=15.0, help="taught yaw half-range [deg]")
    p.add_argument("--inside", type=int, default=10, help="new poses within the taught range")
    p.add_argument("--outside", type=int, default=10, help="new poses beyond it")
    p.add_argument("--outside-factor", type=float, default=1.5, help="outside poses up to this x")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--taught", default=None, help='taught poses "x_mm,y_mm,yaw_deg;..."')
    p.add_argument("--poses", default=None, help='new poses "x_mm,y_mm,yaw_deg;..."')
    p.add_argument("--workers", type=int, default=1, help="parallel runs (threads)")
    p.add_argument("--out", required=True, help="folder for the figure and generalise.json")
    _add_task(p)
    _add_json(p)
    p.set_defaults(handler="app.commands.experiment")
    p = exp.add_parser("tasks", help="every task: teach, learn, execute under disturbances")
    p.add_argument("--task", default=None, metavar="NAME|FILE.toml", help="one task (default: all)")
    p.add_argument("--seed", type=int, default=0, help="the scripted demonstrations' first seed")
    p.add_argument("--trials", type=int, default=4, help="Table 1 trials per frequency")
    p.add_argument("--out", default=None, help="folder for tasks.json and the figure")
    p.add_argument("--markdown", default=None, help="also write the table as a docs page")
    _add_json(p)
    p.set_defaults(handler="app.commands.experiment")

    p = sub.add_parser(
        "sweep",
        help="robustness map: execute a model over a design of cases",
        description="Axes: "
        + "; ".join(
            f"{name} ({text})"
            for name, text in (
                ("amplitude_mm", "vibration amplitude, (0, 5] mm"),
                ("frequency_hz", "vibration frequency, (0, 5] Hz"),
                ("shift_mm", "step shift, [-10, 10] mm"),
                ("controller", "admittance or impedance"),
                ("k_adm_n_per_m", "K_adm, [0, 1000] N/m"),
                ("rc, rc_vibration, rc_translation", "R_c levels, [0, 5]"),
                ("force_limit_n", "[1, 200] N"),
                ("amplitude_limit_mm", "never stop at or below, [0.1, 5] mm"),
                ("amplitude_band_mm", "always stop at limit + band, [0, 2] mm"),
                ("jack_x_mm, jack_y_mm", "jack offset from its default pose, [-60, 60] mm"),
                ("jack_yaw_deg", "jack yaw, [-30, 30] deg"),
                ("seed", "repeat seed: 0 nominal, s > 0 a seeded onset delay"),
            )
        ),
    )
    p.add_argument("--model", required=True, help="model file (.npz) from `learn`")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="grid axis: a,b,c or lo:hi:num (repeat for more axes)",
    )
    p.add_argument(
        "--random",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="random axis: lo:hi or a,b (with --samples)",
    )
    p.add_argument("--samples", type=int, default=0, help="random designs: number of cases")
    p.add_argument("--fixed", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--design", default=None, help="the design as a JSON file instead")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--start-s",
        type=float,
        default=0.0,
        help="skip the reference's first seconds (its free-space approach)",
    )
    p.add_argument("--backend", choices=("serial", "process", "ray"), default="process")
    p.add_argument("--workers", type=int, default=None, help="processes or Ray actors")
    p.add_argument(
        "--ray-address",
        default=None,
        help="Ray cluster to join ('auto'; default $LFD_STUDIO_RAY_ADDRESS)",
    )
    p.add_argument("--out", default=None, help="folder for rows.csv, results.json, PNGs")
    p.add_argument("--heatmap", default=None, metavar="X,Y", help="axes of the figures")
    p.add_argument("--force-unsafe", action="store_true")
    _add_task(p, "the model's")
    p.add_argument("--jsonl", action="store_true", help="one JSON line per finished case")
    _add_json(p)
    p.set_defaults(handler="app.commands.sweep")

    bench = sub.add_parser("bench", help="benchmarks (JSON)").add_subparsers(
        dest="bench_command", metavar="TARGET", required=True
    )
    for name, text in (
        ("sim", "cell real-time factor and controller cost"),
        ("teach", "recording overhead and demonstration synthesis time"),
        ("learn", "DTW/GMR throughput against dtaidistance, tslearn and gmr"),
        ("serve", "live server: real-time ratio, state latency, scene push cost"),
        ("execute", "admittance + evaluation cost per control step"),
        ("sweep", "sweep throughput on serial, process and ray; live real time under load"),
        ("datasets", "LeRobot / robomimic / CSV / NPZ export and import: time and size"),
    ):
        p = bench.add_parser(name, help=text)
        _add_json(p)
        if name == "sim":
            _add_task(p)
        if name == "teach":
            p.add_argument(
                "--no-device", action="store_true", help="skip the devices' latency (Chromium)"
            )
        if name == "sweep":
            p.add_argument("--cases", type=int, default=200, help="cases in the design")
            p.add_argument("--start-s", type=float, default=0.0, help="see `sweep --start-s`")
            p.add_argument("--no-live", action="store_true", help="skip the live-server part")
        if name == "datasets":
            p.add_argument(
                "--count", type=int, default=100, help="the large set's demonstrations (6-1000)"
            )
        p.set_defaults(handler=f"app.commands.bench_{name}")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``lfd-studio`` console script."""
    args = _parser().parse_args(argv)
    module = importlib.import_module(args.handler)
    try:
        return int(module.main(args) or 0)
    except ValueError as exc:  # our error hierarchy derives from ValueError
        print(f"lfd-studio: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"lfd-studio: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
