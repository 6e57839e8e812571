"""The demonstration service: import, delete, scripted synthesis (REST and the viser panel)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from app.errors import Conflict
from app.schemas import SynthesizeIn
from app.services import demo_formats
from app.services.core import Core
from app.services.worker_tasks import cell as worker_cell
from sim.fixture import FixturePose

__all__ = ["delete_demo", "import_demo", "paths", "start_synthesis", "synthesize_into"]


def import_demo(st: Core, kind: str, data: bytes, session: str, name: str | None) -> dict[str, Any]:
    """Parse ``data`` (``kind``: "application/json", "text/csv", else ``.npz``) and store it
    in ``session``; returns the new demonstration's summary.

    Raises:
        MalformedJson / Unprocessable / PayloadTooLarge: a file the formats refuse.
    """
    session_id = st.session_id(session)
    if kind == "application/json":
        demo = demo_formats.parse_json_bytes(data)
    elif kind == "text/csv":
        demo = demo_formats.from_csv(data.decode("utf-8", errors="replace"))
    else:
        demo = demo_formats.from_npz(data)
    demo_id = st.store.demonstrations.add(session_id, demo, name=name)
    return st.store.demonstrations.info(demo_id)


def start_synthesis(st: Core, body: SynthesizeIn) -> dict[str, Any]:
    """Queue ``body.count`` scripted demonstrations into ``body.session`` (the "synth"
    lane); returns the job."""
    session_id = st.session_id(body.session)
    poses = (
        [st.sim.cell.fixture_pose]
        if body.fixture_poses is None
        else [FixturePose.from_mm_deg(p.x_mm, p.y_mm, p.yaw_deg) for p in body.fixture_poses]
    )
    job = st.jobs.submit(
        "synth",
        lambda job: synthesize_into(
            st,
            session_id,
            body.count,
            body.seed,
            body.rate_hz,
            report=job.report,
            stop=job.stop_event,
            poses=poses,
        ),
        ref={"session_id": session_id, "count": body.count, "seed": body.seed},
    )
    return job.as_dict()


def synthesize_into(
    st: Core,
    session_id: int,
    count: int,
    seed: int,
    rate: float,
    *,
    report: Callable[[float, str], None],
    stop: threading.Event,
    poses: Sequence[FixturePose] = (FixturePose(),),
) -> dict[str, Any]:
    """Record ``count`` scripted demonstrations (seeds ``seed``...) into a session in
    this worker's own cell, the jack at ``poses`` cycled over them, each stored in one
    transaction as soon as it is recorded."""
    from sim.demonstrator import synthesize

    cell = worker_cell()
    ids: list[int] = []
    report(0.0, f"0 of {count}")
    for i in range(count):
        if stop.is_set():
            break
        demo = synthesize(cell, seed + i, rate, fixture_pose=poses[i % len(poses)])
        ids.append(st.store.demonstrations.add(session_id, demo, name=f"scripted seed {seed + i}"))
        report((i + 1) / count, f"{i + 1} of {count}")
    return {"session_id": session_id, "demo_ids": ids}


def delete_demo(st: Core, demo_id: int) -> None:
    """Delete demonstration ``demo_id``; 409 while it is being recorded."""
    with st.control:
        if st.sim.recording_id == demo_id:
            raise Conflict(
                f"demonstration {demo_id} is being recorded; POST /api/recordings/stop first"
            )
        st.store.demonstrations.delete(demo_id)


def paths(st: Core, demo_ids: list[int]) -> list[np.ndarray]:
    """The TCP paths (n, 3) [m] of the demonstrations ``demo_ids``, as recorded."""
    return [st.store.demonstrations.get(i)[1].position for i in demo_ids]
