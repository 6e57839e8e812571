"""``lfd-studio deploy``: execute a skill file on a Franka through franky.

``--skill FILE`` (from ``lfd-studio skill export``), ``--robot HOST``, ``--jack-pose
X,Y,Z,YAW`` (the jack's mouth in the robot's base frame, mm and deg), ``--dry-run``
(only the approach), ``--period-ms`` (the outer loop, 1 ms), ``--data`` (the store to
record the run in; default ``./studio-data`` or ``LFD_STUDIO_DATA``). Exit 0 on success
or a dry run, 1 when the run failed or stopped, 2 with one line on stderr for a bad skill
file or pose, a robot that does not answer, Ctrl-C or a lost connection (the arm stopped).
See :mod:`app.services.deploy` and ``docs/skills.md``.
"""

from __future__ import annotations

import argparse
import json

from app.services.deploy import deploy
from app.settings import resolve_data_dir
from app.skill_io import load_skill
from app.store import Store


def main(args: argparse.Namespace) -> int:
    load_skill(args.skill)  # a bad file is refused before the store or the robot is touched
    store = None if args.dry_run else Store.open(resolve_data_dir(args.data))
    try:
        out = deploy(
            args.skill,
            args.robot,
            args.jack_pose,
            dry_run=args.dry_run,
            period=args.period_ms * 1e-3,
            store=store,
            session=args.session,
        )
    finally:
        if store is not None:
            store.close()
    if args.json:
        print(json.dumps(out))
    elif out["outcome"] == "dry_run":
        print(f"dry run: at the approach pose {[round(v, 4) for v in out['approach_m']]} m")
    else:
        s, loop = out["summary"], out["summary"].get("loop", {})
        print(
            f"outcome: {out['outcome']}  (run {out['run_id']}, peak |F| "
            f"{s.get('peak_force_n', 0.0):.1f} N, loop {loop.get('rate_hz', 0.0):.0f} Hz)"
        )
        for e in s.get("events", []):
            print(f"  t={e['t']:7.3f} s  {e['kind']:<14} {e['reason']}")
    return 0 if out["outcome"] in ("success", "dry_run") else 1
