"""The demonstration service: import, delete, scripted synthesis (REST and the viser panel)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from app.errors import Conflict, Missing, Unprocessable
from app.runtime.worker_tasks import cell as worker_cell
from app.schemas import SynthesizeIn
from app.services import datasets, demo_formats
from app.services.core import Core
from app.services.tasks import session_task
from sim.cell.fixture import FixturePose

__all__ = [
    "delete_demo",
    "export_session",
    "import_dataset",
    "import_demo",
    "paths",
    "start_synthesis",
    "synthesize_into",
]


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


def export_session(
    st: Core,
    session_id: int,
    fmt: str,
    fps: float | None = None,
    demo_ids: Sequence[int] | None = None,
) -> tuple[bytes, str, str]:
    """The finished demonstrations of session ``session_id`` as a download in ``fmt``
    (:func:`app.services.datasets.export_bytes`): ``(content, name, media type)``. All of
    them oldest first, or those of ``demo_ids`` in that order.

    Raises:
        NotFound: no such session.
        Missing: one of ``demo_ids`` is not a demonstration of the session.
        Conflict: the session has none yet, or one of ``demo_ids`` is still recording.
    """
    session = st.store.sessions.get(session_id)
    infos = {d["id"]: d for d in st.store.demonstrations.list(session_id)}
    if demo_ids is None:
        ids = [i for i, d in infos.items() if not d["recording"]]
        if not ids:
            raise Conflict(f"session {session['name']!r} has no demonstrations to export yet")
    else:
        ids = _chosen(list(demo_ids), infos, session["name"])
    demos = [st.store.demonstrations.get(i)[1] for i in ids]
    stem = f"{session['name']}_{fmt}".replace("/", "_").replace(" ", "_")
    return datasets.export_bytes(demos, fmt, stem, fps=fps)


def _chosen(ids: list[int], infos: dict[int, dict[str, Any]], session: str) -> list[int]:
    """``ids`` in their order, each once, when each is a finished demonstration of the
    session (``infos``)."""
    ids = list(dict.fromkeys(ids))
    if not ids:
        raise Unprocessable("demo_ids must name one or more demonstrations")
    foreign = [i for i in ids if i not in infos]
    if foreign:
        raise Missing(
            f"demonstrations {foreign} are not in session {session!r}; it holds "
            f"{sorted(infos) or 'none'}"
        )
    recording = [i for i in ids if infos[i]["recording"]]
    if recording:
        raise Conflict(f"demonstrations {recording} are still being recorded")
    return ids


def import_dataset(st: Core, session_id: int, fmt: str, data: bytes) -> list[dict[str, Any]]:
    """Read every demonstration of the upload ``data`` (``fmt``: lerobot, a zipped
    dataset folder, or robomimic, an HDF5 file) and store them in session ``session_id``
    in one transaction; nothing is stored when any is refused. Their summaries."""
    st.store.sessions.get(session_id)
    demos = datasets.read_bytes(data, fmt)
    names = [f"{fmt} episode {i}" for i in range(len(demos))]
    ids = st.store.demonstrations.add_many(session_id, demos, names)
    return [st.store.demonstrations.info(i) for i in ids]


def start_synthesis(st: Core, body: SynthesizeIn) -> dict[str, Any]:
    """Queue ``body.count`` scripted demonstrations into ``body.session`` (the "synth"
    lane); returns the job."""
    session_id = st.session_id(body.session)
    task = session_task(st, session_id)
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
            task=task,
        ),
        ref={"session_id": session_id, "count": body.count, "seed": body.seed},
    )
    return job.as_dict()


def wait_job(st: Core, job_id: int, timeout: float) -> dict[str, Any]:
    """Job ``job_id`` as the API shows it once it has ended, or after ``timeout`` seconds."""
    job = st.jobs.get(job_id)
    assert job is not None, job_id  # just submitted; finished jobs are kept (KEEP_FINISHED)
    st.jobs.wait(job, timeout)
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
    task: Any = None,
) -> dict[str, Any]:
    """Record ``count`` scripted demonstrations (seeds ``seed``...) into a session in
    this worker's own cell, the jack at ``poses`` cycled over them, each stored in one
    transaction as soon as it is recorded; the cell is ``task``'s (a :class:`sim.Task`;
    None: the session's)."""
    from sim.teaching.demonstrator import synthesize

    cell = worker_cell(task if task is not None else session_task(st, session_id))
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
