"""Markdown lines of the viser panel (pure formatting of snapshots and store rows).

Units as shown to the operator: forces in N, positions and lengths in mm,
times in s. Inputs are in SI units (m, N, s) like everywhere else.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from app.schemas import FIXTURE_XY_MM, FIXTURE_YAW_DEG
from app.services.models import pose_inside
from app.viewer.gizmo import DragReport

__all__ = [
    "demo_line",
    "demo_table",
    "drag_line",
    "field_line",
    "model_line",
    "jack_panel_line",
    "pose_line",
    "poses_line",
    "quality_report",
    "readout",
    "run_live",
    "run_outcome",
]

_LEVEL = {"ok": "ok", "caution": "caution", "limit": "**LIMIT**"}
_SIGN = {1: "+", -1: "−", 0: "0"}


def _vec(v: Any, scale: float = 1.0, digits: int = 2) -> str:
    return "(" + ", ".join(f"{float(x) * scale:+.{digits}f}" for x in np.asarray(v)) + ")"


def readout(state: Any, feedback: Any, mode: str) -> str:
    """The live force readout: F, |F| with its level, the TCP and the spring stretch."""
    return (
        f"**F** {_vec(feedback.force)} N · **|F|** {feedback.magnitude:.2f} N "
        f"· {_LEVEL[feedback.level]}  \n"
        f"TCP {_vec(state.tcp_position, 1e3, 1)} mm · spring {feedback.stretch_length * 1e3:.1f} mm"
        f" · depth {state.depth * 1e3:.1f} mm{' · latched' if state.latch else ''} · {mode}"
    )


def drag_line(report: DragReport | None) -> str:
    """The holder's last drag: gizmo displacement and what it did to the target."""
    if report is None:
        return "drag: none yet (drag the gizmo at the plug)"
    clipped = " (clipped to the workspace)" if report.clipped else ""
    return (
        f"drag: handle Δ {_vec(report.handle_delta, 1e3, 2)} mm → target Δ "
        f"{_vec(report.target_delta, 1e3, 2)} mm · scale {report.scale:.2f} · "
        f"{report.moves} moves{clipped}"
    )


def demo_line(info: dict[str, Any]) -> str:
    """One demonstration in a sentence."""
    ok = "success" if info.get("success") else "no success"
    return (
        f"demonstration {info['id']}: {float(info.get('duration_s') or 0):.1f} s, {ok}, "
        f"peak {float(info.get('peak_force_n') or 0):.1f} N ({info['status']})"
    )


def demo_table(demos: list[dict[str, Any]]) -> str:
    """The session's demonstrations as a markdown table."""
    if not demos:
        return "_no demonstrations in this session_"
    rows = ["| # | duration | success | peak force |", "|---:|---:|:---:|---:|"]
    for d in demos:
        if d["recording"]:
            rows.append(f"| {d['id']} | recording… | | |")
            continue
        ok = "✓" if d.get("success") else "✗"
        rows.append(
            f"| {d['id']} | {float(d.get('duration_s') or 0):.1f} s | {ok} | "
            f"{float(d.get('peak_force_n') or 0):.1f} N |"
        )
    return "\n".join(rows)


def quality_report(meta: dict[str, Any]) -> str:
    """The learned model's quality report in two sentences."""
    q = meta.get("quality") or {}
    dry = meta.get("dry_run") or {}
    outliers = q.get("outlier_indices") or []
    verdict = "safe" if dry.get("safe") else "UNSAFE: " + "; ".join(dry.get("reasons") or [])
    return (
        f"RMS error to the demos: {float(q.get('mean_rms_position_error_m') or 0) * 1e3:.2f} mm, "
        f"{float(q.get('mean_rms_force_error_n') or 0):.2f} N; smoother than every demo: "
        f"{'yes' if q.get('reference_smoother_than_all') else 'no'}; outliers: "
        f"{len(outliers)}. Dry run: {verdict}."
    )


def model_line(info: dict[str, Any], live: dict[str, float] | None = None) -> str:
    """A ready model: demos, duration, quality report; with the live jack pose ``live``
    (x_mm, y_mm, yaw_deg) also where it was taught and whether ``live`` lies inside."""
    meta = info.get("metadata") or {}
    line = (
        f"model {info['id']} ready: {len(info.get('demo_ids') or [])} demos, "
        f"{float(meta.get('duration_s') or 0):.1f} s  \n{quality_report(meta)}"
    )
    return line if live is None else f"{line}  \n{poses_line(meta, live)}"


_DEFAULT_POSE = {"x_mm": 0.0, "y_mm": 0.0, "yaw_deg": 0.0}


def _signed(v: float) -> str:
    return f"{'+' if v >= 0 else '−'}{abs(v):.1f}"


def _span(values: list[float], unit: str) -> str:
    lo, hi = min(values), max(values)
    return f"{_signed(lo)}{unit}" if hi - lo < 0.05 else f"{_signed(lo)}…{_signed(hi)}{unit}"


def pose_line(pose: dict[str, float]) -> str:
    """A jack pose (offsets from the default): ``x +20.0 mm, y −15.0 mm, yaw +10.0°``."""
    return (
        f"x {_signed(pose['x_mm'])} mm, y {_signed(pose['y_mm'])} mm, "
        f"yaw {_signed(pose['yaw_deg'])}°"
    )


def jack_panel_line(pose: dict[str, float], busy: bool, error: str | None) -> str:
    """The panel's jack line: the live pose, the allowed range, why it cannot move now,
    and the last refusal."""
    at = "default pose" if not any(abs(v) > 1e-9 for v in pose.values()) else pose_line(pose)
    lines = [
        f"jack: {at}  \nallowed: x, y within ±{FIXTURE_XY_MM:g} mm, yaw within "
        f"±{FIXTURE_YAW_DEG:g}° (or drag the gizmo at the jack)"
    ]
    if busy:
        lines.append("a run or a recording is active: the jack stays where it is")
    if error:
        lines.append(f"**refused**: {error}")
    return "  \n".join(lines)


def poses_line(meta: dict[str, Any], live: dict[str, float]) -> str:
    """Where a model was taught (the range of its demonstrations' jack poses), whether it
    is task-parameterised, and whether the live pose ``live`` lies inside that range."""
    taught = meta.get("taught_poses") or [_DEFAULT_POSE]
    distinct = {tuple(round(p[k], 3) for k in _DEFAULT_POSE) for p in taught}
    ranges = ", ".join(
        f"{k.split('_')[0]} {_span([p[k] for p in taught], unit)}"
        for k, unit in (("x_mm", " mm"), ("y_mm", " mm"), ("yaw_deg", "°"))
    )
    where = (
        f"taught at {len(distinct)} poses: {ranges}"
        if len(distinct) > 1
        else (f"taught at {ranges}")
    )
    kind = "task-parameterised" if meta.get("task_frames") else "plain (base frame)"
    inside = (
        "live pose inside the taught range"
        if pose_inside(taught, live)
        else "**live pose outside the taught range**"
    )
    return f"jack: {where} · {kind} · {inside}"


def field_line(model_id: int, verdict: dict[str, Any]) -> str:
    """The force field's dry-run verdict."""
    if verdict.get("safe"):
        head = "**safe**"
    else:
        head = "**unsafe**: " + "; ".join(verdict.get("reasons") or [])
    return (
        f"force field of model {model_id}: {head} · min clearance "
        f"{float(verdict.get('min_clearance_mm') or 0):.2f} mm · max predicted force "
        f"{float(verdict.get('max_predicted_force_n') or 0):.1f} N"
    )


def run_live(kind: str, run_id: int, live: dict[str, Any]) -> str:
    """A running run's evaluation: S and H per axis, the class and R_c."""
    s = " ".join(_SIGN.get(int(v), "?") for v in live.get("state", [0, 0, 0]))
    h = ", ".join(str(int(v)) for v in live.get("changes", [0, 0, 0]))
    rc = ", ".join(f"{float(v):.2f}" for v in live.get("rc", [1, 1, 1]))
    return (
        f"{kind} run {run_id}: {live.get('phase')} {float(live.get('progress', 0)):.0%}  \n"
        f"S (x y z) {s} · H {h} · class **{live.get('classification')}** · Rc {rc}"
    )


def run_outcome(kind: str, info: dict[str, Any]) -> str:
    """A finished run's outcome."""
    out = info.get("outcome") or {}
    if "error" in out:
        return f"{kind} run {info['id']} {info['status']}: {out['error']}"
    depth = float(out.get("final_depth_m") or 0) * 1e3
    return (
        f"{kind} run {info['id']} **{info['status']}**: depth {depth:.1f} mm, latch "
        f"{'engaged' if out.get('latch') else 'open'}, peak "
        f"{float(out.get('peak_force_n') or 0):.1f} N, class {out.get('classification', 'none')}"
        + (f" ({out['reason']})" if out.get("reason") else "")
    )
