"""A held-out API fuzz: the suite's two passes (``test_hardening_fuzz.py``) with a seed
the suite does not use, and the slowest answers.

Run it as ``.venv/bin/python -m tests.app.fuzz_heldout --seed N``: the same app, seeded
rows, bounds and checks (every phase, every default check) as the suite's passes, on a
seed of your choosing, so a rule that the suite's seed happens to miss shows up. It
prints each pass's report (cases per phase, statuses, failures, the five slowest
answers) and exits 1 when either pass has a failure or an answer took longer than
``--slowest-s``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from schemathesis.python import asgi

from tests.app.conftest import make_client
from tests.app.fuzz_harness import AUTH, TOKEN, Fuzz, _engine
from tests.app.test_hardening_fuzz import _seed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="a held-out API fuzz (see the module docstring)")
    parser.add_argument("--seed", type=int, required=True, help="the engine's seed")
    parser.add_argument("--slowest-s", type=float, default=2.0, help="longest answer allowed")
    args = parser.parse_args(argv)
    from app.server import create_app
    from app.settings import Settings

    ok = True
    with tempfile.TemporaryDirectory(prefix="lfd-fuzz-") as tmp:
        settings = Settings(
            data_dir=Path(tmp), port=0, viser_port=0, sample=False, token=TOKEN, viser=False
        )
        app = create_app(settings)
        try:
            with make_client(app) as client:
                fz = Fuzz(app, client)
                _seed(fz)
                for name, headers in (("without the token", {}), ("with the token", AUTH)):
                    fz.idle()
                    report = _engine(fz, headers=headers, seed=args.seed)
                    fz.idle()
                    print(f"seed {args.seed}, " + report.text(name), flush=True)
                    print(f"  failures: {len(set(report.failures))}", flush=True)
                    slow = report.slowest[0][0] if report.slowest else 0.0
                    ok = ok and not report.failures and slow <= args.slowest_s
        finally:
            asgi.shutdown_lifespans()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
