"""``lfd-studio experiment generalise``: does the skill follow the jack to new poses?

Teaches ``--demos`` N scripted demonstrations (seeded) at ``--taught-poses`` K
jack poses spread over +-``--range-mm`` and +-``--range-deg`` (or the poses
of ``--taught "x_mm,y_mm,yaw_deg;..."``), learns a task-parameterised model
and a plain model from the same demonstrations, and executes both at
``--inside`` new poses within the taught range and ``--outside`` poses beyond
it, up to ``--outside-factor`` times it (or at ``--poses "..."``). A pose is
*inside* when it lies within the box spanned by the taught poses' x, y and
yaw, per axis (see :mod:`sim.experiments.generalise`). New poses are drawn over the
nominal range (+-``--range-mm``, +-``--range-deg``, which the spread taught
poses span); with ``--taught`` give the range to match, or ``--poses``.

Writes ``tp_model.npz`` and ``plain_model.npz`` (for ``lfd-studio execute
--model ... --fixture-pose ...``), ``generalise_poses.png`` (the new poses by outcome, one panel per
model, a short line along each jack's latch side for its yaw, the taught
poses as black stars, the taught box dashed) and ``generalise.json`` into
``--out``; ``--task NAME|FILE.toml`` picks the assembly task (default RJ45).
Prints a table, or with ``--json`` one object: ``{"rows": [{"pose":
[x_mm, y_mm, yaw_deg], "inside", "model": "tp"|"plain", "outcome", "success",
"stopped", "peak_force_n", "final_depth_mm", "latch", "stop_reason"}, ...],
"rates": {model: {"inside"|"outside"|"all": {"success", "runs", "rate"}}},
"taught_poses", "taught_box", "demos", "figure", "wall_s", ...}``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

from app.commands._poses import parse_poses
from app.commands._progress import Progress
from app.commands._task import task_from
from sim.errors import InvalidParameter
from sim.experiments.generalise_experiment import (
    GeneraliseConfig,
    generalise_experiment,
    teach_and_learn,
)

_COLOURS = {"success": "tab:green", "failed": "tab:orange", "stopped": "tab:red"}


def _config(args: argparse.Namespace) -> GeneraliseConfig:
    return GeneraliseConfig(
        demos=args.demos,
        taught_poses=args.taught_poses,
        taught_xy=args.range_mm / 1e3,
        taught_yaw=math.radians(args.range_deg),
        inside=args.inside,
        outside=args.outside,
        outside_factor=args.outside_factor,
        seed=args.seed,
        taught=None if args.taught is None else tuple(parse_poses(args.taught, "--taught")),
        poses=None if args.poses is None else tuple(parse_poses(args.poses, "--poses")),
        task=task_from(getattr(args, "task", None)),
    )


def _plot(result: dict[str, Any], cfg: GeneraliseConfig, path: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), sharex=True, sharey=True)
    lo, hi = result["taught_box"]["lo"], result["taught_box"]["hi"]
    lim = 60.0
    tick = 5.0  # yaw line length [mm]

    def yaw_line(ax: Any, x: float, y: float, yaw_deg: float, **kw: Any) -> None:
        a = math.radians(yaw_deg)  # the jack's +y (latch side) is base +y turned by yaw
        ax.plot([x, x - tick * math.sin(a)], [y, y + tick * math.cos(a)], lw=1.2, **kw)

    for ax, name, title in zip(axes, ("tp", "plain"), ("task-parameterised", "plain"), strict=True):
        ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ls="--"))
        reach = cfg.outside_factor * cfg.taught_xy * 1e3  # where the outside poses are drawn
        ax.add_patch(Rectangle((-reach, -reach), 2 * reach, 2 * reach, fill=False, ls=":"))
        for r in (r for r in result["rows"] if r["model"] == name):
            x, y, yaw = r["pose"]
            colour = _COLOURS[r["outcome"]]
            ax.plot(x, y, "o" if r["inside"] else "D", color=colour, ms=7)
            yaw_line(ax, x, y, yaw, color=colour)
        for x, y, yaw in result["taught_poses"]:
            ax.plot(x, y, "*", color="k", ms=13)
            yaw_line(ax, x, y, yaw, color="k")
        rate = result["rates"][name]
        ax.set_title(
            f"{title}: inside {rate['inside']['success']}/{rate['inside']['runs']}, "
            f"outside {rate['outside']['success']}/{rate['outside']['runs']}",
            fontsize=10,
        )
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("jack x offset [mm]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("jack y offset [mm]")
    handles = [Line2D([], [], marker="o", ls="", color=c, label=k) for k, c in _COLOURS.items()]
    handles += [
        Line2D([], [], marker="*", ls="", color="k", ms=11, label="taught"),
        Line2D([], [], marker="D", ls="", color="grey", label="outside (o: inside)"),
    ]
    axes[1].legend(handles=handles, fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def main(args: argparse.Namespace) -> int:
    cfg = _config(args)
    if not 1 <= args.workers <= 16:
        raise InvalidParameter(f"--workers must be within [1, 16], got {args.workers}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InvalidParameter(f"--out must be a folder, but {out} is a file")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    bars = Progress(bool(args.json))

    def progress(fraction: float) -> None:
        bars("teach, learn, execute", fraction)

    from app.model_io import save_model

    share = (cfg.demos + 2.0) / (cfg.demos + 2.0 + 2 * len(cfg.new_list()))
    demos, models = teach_and_learn(cfg, progress=lambda f: progress(share * f))
    assert models is not None  # no stop event: never stopped early
    files = {name: str(save_model(m, out / f"{name}_model.npz")) for name, m in models.items()}
    result = generalise_experiment(
        cfg,
        progress=lambda f: progress(share + (1.0 - share) * f),
        workers=args.workers,
        models=models,
        demos=demos,
    )
    bars.close()
    result["models"] = files
    result["figure"] = _plot(result, cfg, out / "generalise_poses.png")
    result["wall_s"] = round(time.perf_counter() - t0, 2)
    result["config"] = {
        "demos": cfg.demos,
        "taught_poses": cfg.taught_poses,
        "range_mm": cfg.taught_xy * 1e3,
        "range_deg": math.degrees(cfg.taught_yaw),
        "outside_factor": cfg.outside_factor,
        "seed": cfg.seed,
        "task": cfg.task.name,
    }
    (out / "generalise.json").write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{'model':<6} {'x mm':>7} {'y mm':>7} {'yaw':>6} {'where':<8} {'outcome':<8} peak |F|")
    for r in result["rows"]:
        x, y, yaw = r["pose"]
        print(
            f"{r['model']:<6} {x:7.1f} {y:7.1f} {yaw:6.1f} "
            f"{'inside' if r['inside'] else 'outside':<8} {r['outcome']:<8} "
            f"{r['peak_force_n']:6.2f} N" + (f"  ({r['stop_reason']})" if r["stop_reason"] else "")
        )
    for name, rate in result["rates"].items():
        text = ", ".join(f"{k} {v['success']}/{v['runs']}" for k, v in rate.items())
        print(f"success ({name}): {text}")
    print(f"wrote {result['figure']}, {out / 'generalise.json'} ({result['wall_s']:.1f} s)")
    return 0
