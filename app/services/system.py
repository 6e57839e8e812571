"""The studio's own state: the live snapshot as JSON, health and diagnostics."""

from __future__ import annotations

import time
from typing import Any

from app import limits
from app.services.core import Core

__all__ = ["diagnostics", "health", "state_dict"]


def state_dict(st: Core) -> dict[str, Any]:
    """The latest simulation snapshot as JSON-ready values (SI units, base frame)."""
    snap = st.sim.snapshot()
    s, fb = snap.state, snap.feedback
    return {
        "tick": snap.tick,
        "sim_time": s.time,
        "sim_clock": snap.sim_clock,
        "mode": snap.mode,
        "tcp_position": s.tcp_position.tolist(),
        "tcp_quat": s.tcp_quat.tolist(),
        "tcp_velocity": s.tcp_velocity.tolist(),
        "target": s.target.tolist(),
        "force": s.force.tolist(),
        "torque": s.torque.tolist(),
        "force_magnitude": fb.magnitude,
        "force_level": fb.level,
        "force_warning": fb.warning,
        "force_fraction": fb.fraction,
        "task": st.sim.cell.task.name,  # the live cell's (POST /api/sessions/{id}/activate)
        "scene_rebuilds": getattr(st.scene, "rebuilds", 0),
        "fixture_pose": st.sim.cell.fixture_pose.as_mm_deg(),
        "fixture_offset": s.fixture_offset,
        "fixture_offset_mm": s.fixture_offset * 1e3,
        "depth": s.depth,
        "depth_mm": s.depth * 1e3,
        "latch": s.latch,
        "latch_angle": s.latch_angle,
        "success": s.success,
        "held": snap.held,
        "scale": snap.scale,
        "recording": snap.recording,
        "run": snap.run,
        "realtime": snap.realtime,
        "wall": snap.wall,
    }


def health(st: Core) -> dict[str, Any]:
    """Is the studio up: simulation, store, sample session, limits and URLs."""
    snap = st.sim.snapshot()
    return {
        "status": "ok" if st.sim.alive else "degraded",
        "version": _version(),
        "uptime_s": round(time.monotonic() - st.started, 3),
        "sim": {"alive": st.sim.alive, "tick": snap.tick, "mode": snap.mode, **snap.realtime},
        "store": {
            "path": str(st.store.path),
            "schema_version": st.store.schema_version,
            "recovered": st.store.recovery.as_dict(),
        },
        "sample": st.sample.as_dict(),
        # The page asks for the token once when this is true (then sends
        # "Authorization: Bearer <token>" with every POST/PUT/DELETE).
        "auth_required": st.settings.token is not None,
        "limits": limits.describe(),
        "urls": {"api": st.api_url, "docs": _join(st.api_url, "/docs"), "viser": st.viser_url},
    }


def diagnostics(st: Core) -> dict[str, Any]:
    """Tick cost, scene push cost per frame (``scene_push_ms``), handle-to-target ticks,
    real-time ratio, re-syncs, the store writer's errors and the store's row counts."""
    return {
        "sim": st.sim.stats(),
        "writer": {"errors": st.writer.errors, "last_error": st.writer.last_error},
        "store": st.store.counts(),
        "scene": {
            "frames": st.scene.frames if st.scene else 0,
            "still": st.scene.still if st.scene else 0,
            "url": st.viser_url,
        },
        "jobs": [j.as_dict() for j in st.jobs.list()][-20:],
    }


def _join(base: str | None, path: str) -> str | None:
    return None if base is None else base.rstrip("/") + path


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lfd-studio")
    except PackageNotFoundError:
        return "0+unknown"
