"""What the viser panel's buttons do: the same service functions as the REST API.

:class:`StudioActions` is shared by every client's panel. Each action calls
what the matching REST route calls (:mod:`app.services`: the recording
service, ``models.create_model``, ``demos.delete_demo``, the run service, the
simulation thread), so the browser
panel and REST behave alike and refuse alike (the panel shows the REST
error's detail). Actions run in viser's callback thread pool and return
quickly: learning and the force field go to the "learn" job lane, runs to
the simulation thread; :meth:`StudioActions.poll` (the view loop, ~10 Hz)
notices when they finish, draws their results and says so in
:class:`ViewState`, which every panel renders.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.errors import Conflict, Unprocessable
from app.schemas import FixturePoseIn, LearnIn, RecordingStartIn, RunIn
from app.services import demos, fixture, models
from app.services.jobs import Job
from app.services.studio import Studio
from app.store import SAMPLE_SESSION
from app.viewer import text as gui_text
from app.viewer.overlays import Overlays
from app.viewer.preview import ReferencePreview

log = logging.getLogger("lfd_studio.gui")

__all__ = ["LEARN_STAGES", "StudioActions", "ViewState"]

#: Stages of a learning job in order (the progress bar spans all of them).
LEARN_STAGES = ("loading", "segmentation", "dtw", "gmm", "gmr", "dry_run")
#: notify_all(title, body, colour)
NotifyAll = Callable[[str, str, str], None]


@dataclass(eq=False)
class ViewState:
    """What every panel shows besides the live snapshot (written by the actions).

    Attributes:
        session: the session the panel works in (by name).
        model_id: the model playback, force field and execution use.
        demos_mode: "raw" or "aligned" demonstration lines.
        learn_progress: 0-1 across :data:`LEARN_STAGES`; learn_text / field_text /
            run_text: markdown status lines.
        sessions / demos / models: the store's lists (refreshed about once a second).
    """

    session: str = SAMPLE_SESSION
    model_id: int | None = None
    demos_mode: str = "raw"
    learn_progress: float = 0.0
    learn_text: str = "no model yet: press Learn"
    field_text: str = "force field: not computed"
    run_text: str = "no run yet"
    sessions: list[str] = field(default_factory=list)
    demos: list[dict[str, Any]] = field(default_factory=list)
    models: list[dict[str, Any]] = field(default_factory=list)


@dataclass(eq=False)
class _Tracked:
    job: Job | None = None
    model_id: int | None = None
    run_id: int | None = None
    kind: str = ""


class StudioActions:
    """The panel's actions on one studio (see the module doc)."""

    def __init__(
        self,
        st: Studio,
        overlays: Overlays,
        notify_all: NotifyAll,
        preview: ReferencePreview | None = None,
    ) -> None:
        self.st, self.overlays, self._notify_all = st, overlays, notify_all
        self.preview = preview
        self.state = ViewState()
        self._lock = threading.Lock()
        self._learn = _Tracked()
        self._field = _Tracked()
        self._run = _Tracked()
        self._described: tuple[int | None, str] = (-1, "")  # (model, pose) learn_text shows
        self.refresh_lists()

    # -- teaching and recording -----------------------------------------------------------

    def record(self) -> None:
        self.st.recordings.start(
            RecordingStartIn.model_validate({"session": self.state.session, "source": "gizmo"})
        )

    def stop_recording(self) -> str:
        info = self.st.recordings.stop()
        self.refresh_lists()
        return gui_text.demo_line(info)

    def reset(self) -> None:
        self.st.sim.reset()

    def set_scale(self, scale: float) -> None:
        self.st.sim.set_scale(scale)

    # -- the jack ------------------------------------------------------------------------

    def move_jack(self, x_mm: float, y_mm: float, yaw_deg: float) -> dict[str, Any]:
        """Move the live jack (offsets from the default pose [mm, mm, deg]), as
        ``PUT /api/fixture``; refused while recording or running, or out of range."""
        body = FixturePoseIn.model_validate({"x_mm": x_mm, "y_mm": y_mm, "yaw_deg": yaw_deg})
        return fixture.set_fixture_pose(self.st, body)

    def live_pose(self) -> dict[str, float]:
        """The live jack's pose: x_mm, y_mm, yaw_deg (offsets from the default pose)."""
        return self.st.sim.cell.fixture_pose.as_mm_deg()

    def pose_changed(self) -> None:
        """The jack moved: redescribe the model (inside/outside its taught range) and
        redraw a shown tube where the live pose puts it."""
        self.refresh_lists()
        if self.overlays.counts.get("tube") is not None and self.state.model_id is not None:
            try:
                self.show_reference()
            except Exception:  # noqa: BLE001 - the model vanished: leave the tube
                log.exception("redrawing the tube after the jack moved failed")

    # -- demonstrations --------------------------------------------------------------------

    def delete_demo(self, demo_id: int) -> None:
        demos.delete_demo(self.st, demo_id)
        self.refresh_lists()

    def show_demos(self, mode: str) -> int:
        """Draw the session's demonstrations, ``mode`` "raw" (as recorded) or "aligned"
        (warped onto the selected model's time base); returns how many."""
        self.state.demos_mode = mode
        if mode == "aligned":
            model_id = self._need_model()
            info, arrays = self.st.store.models.load(model_id)
            paths = list(np.asarray(arrays["aligned_position"]))
            ids = [int(i) for i in info.get("demo_ids") or range(1, len(paths) + 1)]
        else:
            ids = [int(d["id"]) for d in self.state.demos if not d["recording"]]
            paths = demos.paths(self.st, ids)
        if not paths:
            raise Unprocessable(f"session {self.state.session!r} has no demonstrations to show")
        self.overlays.show_demos(paths, ids if len(ids) == len(paths) else None)
        return len(paths)

    def hide_demos(self) -> None:
        self.overlays.hide("demos")

    # -- learning ------------------------------------------------------------------------

    def learn(self) -> int:
        """Learn from the session's complete demonstrations in the background (as
        ``POST /api/models`` with ``wait: false``); returns the new model's id."""
        ids = [int(d["id"]) for d in self.state.demos if d["status"] == "complete"]
        if len(ids) < 2:
            raise Unprocessable(
                f"session {self.state.session!r} has {len(ids)} complete demonstration(s); "
                "learning needs at least 2 (record more, or pick another session)"
            )
        with self._lock:
            if self._learn.job is not None and self._learn.job.active:
                raise Conflict(f"model {self._learn.model_id} is still being learned")
            out = models.create_model(
                self.st, LearnIn.model_validate({"demo_ids": ids, "wait": False})
            )
            model_id = int(out["id"])
            self._learn = _Tracked(self.st.jobs.find("learn", model_id=model_id), model_id)
        self.state.learn_progress = 0.0
        self.state.learn_text = f"model {model_id}: learning from {len(ids)} demonstrations"
        return model_id

    def select_model(self, model_id: int | None) -> None:
        self.state.model_id = model_id

    def show_reference(self) -> int:
        """Draw the selected model's tube and expected force where the live jack stands
        (:func:`app.services.models.model_at_live`), and put the preview plug at its
        start; returns the ellipsoids."""
        model = models.model_at_live(self.st, self._need_model())
        self.overlays.show_reference(model.position, model.position_cov, model.force)
        if self.preview is not None:
            self.preview.show(model.t, model.position, self.st.sim.snapshot().state.tcp_quat)
        return self.overlays.counts.get("tube", 0)

    def hide_reference(self) -> None:
        """Remove the tube, its centre line and expected force, and the preview plug."""
        self.overlays.hide("tube", "reference", "expected_force")
        if self.preview is not None:
            self.preview.hide()

    def force_field(self) -> None:
        """Compute the selected model's field on a grid slice and its dry-run verdict in
        the "learn" lane (a worker's own cell); :meth:`poll` draws it."""
        model_id = self._need_model()

        def work(job: Job) -> dict[str, Any]:
            job.report(0.1, "field")
            return models.force_field(self.st, model_id)

        job = self.st.jobs.submit("learn", work, ref={"field_of_model": model_id})
        self._field = _Tracked(job, model_id)
        self.state.field_text = f"force field of model {model_id}: computing"

    # -- runs -------------------------------------------------------------------------------

    def playback(self) -> int:
        """Show the reference and follow it in the live cell: a real-time run with
        admittance off and no disturbance. Returns the run id."""
        self.show_reference()
        return self._start_run(
            RunIn.model_validate({"model_id": self._need_model(), "admittance": False}), "playback"
        )

    def execute(self, kind: str, frequency_hz: float, amplitude_mm: float, shift_mm: float) -> int:
        """Execute the selected model with admittance control under a disturbance
        ("none", "vibration" of ``amplitude_mm`` at ``frequency_hz``, "shift" by
        ``shift_mm`` along Y); returns the run id."""
        values: dict[str, Any] = {"kind": kind}
        if kind == "vibration":
            values |= {"frequency_hz": frequency_hz, "amplitude_mm": amplitude_mm}
        elif kind == "shift":
            values["shift_mm"] = shift_mm
        body = RunIn.model_validate({"model_id": self._need_model(), "disturbance": values})
        return self._start_run(body, "execution")

    def stop_run(self) -> None:
        run_id = self._run.run_id
        if run_id is None or self.st.runs.active != run_id:
            raise Conflict("no run started from this panel is active")
        self.st.runs.stop(run_id)

    def _start_run(self, body: Any, kind: str) -> int:
        info = self.st.runs.start(body)
        run_id = int(info["id"])
        self._run = _Tracked(run_id=run_id, model_id=body.model_id, kind=kind)
        self.state.run_text = f"{kind} run {run_id} of model {body.model_id}: starting"
        return run_id

    def _need_model(self) -> int:
        if self.state.model_id is None:
            raise Unprocessable("no model selected: press Learn first (or pick a ready model)")
        return self.state.model_id

    # -- polling (the view loop) -----------------------------------------------------------

    def refresh_lists(self) -> None:
        """Re-read sessions, the session's demonstrations and its ready models."""
        store, s = self.st.store, self.state
        s.sessions = [x["name"] for x in store.sessions.list()]
        try:
            sid = self.st.session_id(s.session)
        except Exception:  # noqa: BLE001 - the session vanished: back to the default
            s.session = SAMPLE_SESSION
            sid = self.st.session_id(s.session)
        s.demos = store.demonstrations.list(sid)
        s.models = [m for m in store.models.list(sid) if m["status"] == "ready"]
        if s.model_id is None and s.models:
            s.model_id = int(s.models[-1]["id"])
        live = self.live_pose()
        key = (s.model_id, repr(sorted(live.items())))
        if self._learn.job is None and key != self._described:
            self._described = key
            ready = [m for m in s.models if m["id"] == s.model_id]
            s.learn_text = (
                gui_text.model_line(ready[0], live) if ready else "no model yet: press Learn"
            )

    def poll(self) -> None:
        """Advance the status of the learning, field and run work started here."""
        self._poll_learn()
        self._poll_field()
        self._poll_run()

    def _poll_learn(self) -> None:
        tr = self._learn
        job = tr.job
        if job is None:
            return
        stage = job.stage if job.stage in LEARN_STAGES else "loading"
        self.state.learn_progress = (LEARN_STAGES.index(stage) + job.progress) / len(LEARN_STAGES)
        if job.active:
            self.state.learn_text = f"model {tr.model_id}: {stage} ({job.progress:.0%})"
            return
        self._learn = _Tracked()
        if job.status != "done":
            self.state.learn_text = f"model {tr.model_id} failed: {job.error}"
            self._notify_all("Learning failed", str(job.error), "red")
            return
        self.state.learn_progress = 1.0
        self.state.model_id = tr.model_id
        self.refresh_lists()
        info = self.st.store.models.get(int(tr.model_id or 0))
        meta = info.get("metadata") or {}
        live = self.live_pose()
        self.state.learn_text = gui_text.model_line(info, live)
        self._described = (tr.model_id, repr(sorted(live.items())))
        count = self.show_reference()
        self._notify_all(
            f"Model {tr.model_id} learned",
            gui_text.quality_report(meta) + f" Tube: {count} ellipsoids.",
            "green",
        )

    def _poll_field(self) -> None:
        tr = self._field
        job = tr.job
        if job is None or job.active:
            return
        self._field = _Tracked()
        if job.status != "done":
            self.state.field_text = f"force field of model {tr.model_id} failed: {job.error}"
            return
        res = job.result
        self.overlays.show_field(np.array(res["points"]), np.array(res["vectors"]))
        self.state.field_text = gui_text.field_line(int(tr.model_id or 0), res["verdict"])

    def _poll_run(self) -> None:
        tr = self._run
        if tr.run_id is None:
            return
        live = self.st.sim.snapshot().run
        if live is not None and live.get("run_id") == tr.run_id:
            self.state.run_text = gui_text.run_live(tr.kind, tr.run_id, live)
            return
        info = self.st.store.runs.get(tr.run_id)
        if info["active"]:
            return
        self._run = _Tracked()
        self.state.run_text = gui_text.run_outcome(tr.kind, info)
        color = "green" if info["status"] == "succeeded" else "yellow"
        self._notify_all(f"Run {tr.run_id} {info['status']}", self.state.run_text, color)
