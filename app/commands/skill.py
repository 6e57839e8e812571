"""``lfd-studio skill export``: a learned model at a jack pose as a skill file.

``--model M`` (a model ``.npz`` that ``learn`` wrote), ``--fixture-pose x_mm,y_mm,yaw_deg``
(offsets from the default pose; a task-parameterised model is moved there, a plain one
runs as taught), ``--out skill.npz``. The safety stop's limits go into the header
(``--force-limit-n``, ``--amplitude-limit-mm``, ``--amplitude-band-mm``). Prints the file
and its size, or with ``--json`` one object ``{"out", "task", "steps", "rate_hz",
"fixture_pose", "stiffness_n_per_m": [min, max]}``. The format is ``docs/skills.md``.
"""

from __future__ import annotations

import argparse
import json

from app.commands._poses import parse_poses
from app.commands._task import cell_of, model_task
from app.model_io import load_model
from app.skill_io import export_skill, save_skill
from sim import EvaluationConfig, InvalidParameter


def main(args: argparse.Namespace) -> int:
    pose = None
    if args.fixture_pose is not None:
        poses = parse_poses(args.fixture_pose, "--fixture-pose")
        if len(poses) != 1:
            raise InvalidParameter('--fixture-pose takes one pose "x_mm,y_mm,yaw_deg"')
        pose = poses[0]
    if not str(args.out).endswith(".npz"):
        raise InvalidParameter(f"--out must name a .npz file, got {args.out!r}")
    model = load_model(args.model)
    cell = cell_of(model_task(model, args.task), pose)
    evaluation = EvaluationConfig.with_limits(
        force_limit_n=args.force_limit_n,
        amplitude_limit_mm=args.amplitude_limit_mm,
        amplitude_band_mm=args.amplitude_band_mm,
    )
    skill = export_skill(model, cell, evaluation, provenance={"model_file": str(args.model)})
    path = save_skill(skill, args.out)
    k = skill.stiffness[:, :3]
    out = {
        "out": str(path),
        "task": skill.task,
        "steps": int(skill.t.shape[0]),
        "rate_hz": skill.rate,
        "fixture_pose": cell.fixture_pose.as_mm_deg(),
        "stiffness_n_per_m": [float(k.min()), float(k.max())],
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"skill {path} ({path.stat().st_size / 1e3:.0f} kB): {skill.task}, "
            f"{out['steps']} steps at {skill.rate:g} Hz, stiffness {k.min():.0f}-{k.max():.0f} N/m"
        )
    return 0
