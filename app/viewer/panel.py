"""One browser's viser panel: control, view, teaching, demonstrations, learning, execution.

Each connected client gets its own :class:`ClientPanel` (``client.gui``), so
the holder of control sees it enabled while the others see it disabled with a
label naming the holder. The widgets call :class:`~app.viewer.actions.StudioActions`
(clicks from a client without control are refused with a notice) and are
redrawn by the view loop from the latest snapshot and the shared
:class:`~app.viewer.actions.ViewState`; every redraw sends only what changed.
The *View* folder (camera presets, the arm's look, the colour legend) and the
reference preview's time slider call :class:`~app.viewer.display.Display`;
camera presets move only this browser's camera and need no control.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
import viser.uplot

from app.errors import Unprocessable
from app.schemas import FIXTURE_XY_MM, FIXTURE_YAW_DEG
from app.viewer import text as gui_text
from app.viewer.actions import StudioActions
from app.viewer.camera import PRESETS
from app.viewer.control import ControlLock
from app.viewer.display import ARM_CHOICES, Display
from app.viewer.fixture_gizmo import BUSY_MODES

log = logging.getLogger("lfd_studio.gui")

__all__ = ["ClientPanel"]

#: notify(client_id, title, body, colour)
Notify = Callable[[int, str, str, str], None]
_NONE = "—"
#: The camera buttons' labels, one per :data:`~app.viewer.camera.PRESETS` entry.
CAMERA_LABELS: dict[str, str] = dict(
    zip(("Overview", "Jack close-up", "Follow plug"), PRESETS, strict=True)
)


def _error_text(exc: BaseException) -> str:
    from pydantic import ValidationError

    from app.errors import error_detail, studio_fault

    if isinstance(exc, ValidationError):
        return "; ".join(str(e.get("msg", e)) for e in exc.errors())
    if studio_fault(exc):
        log.error("panel action failed", exc_info=exc)
    return error_detail(exc)


class ClientPanel:
    """The panel of one client (built in viser's thread pool at connect time)."""

    def __init__(
        self,
        client: viser.ClientHandle,
        actions: StudioActions,
        control: ControlLock,
        notify: Notify,
        display: Display,
        jack_errors: dict[int, str] | None = None,
    ) -> None:
        self.cid = client.client_id
        self.client = client
        self._actions, self._control, self._notify = actions, control, notify
        self._display = display
        #: The last refusal to move the jack, per browser (shared with its jack gizmo).
        self._jack_errors: dict[int, str] = {} if jack_errors is None else jack_errors
        #: This browser's camera follows the plug; the preset picked last.
        self.following = False
        self.camera_name = "overview"
        self._sent: dict[tuple[int, str], Any] = {}
        self._controls: list[Any] = []
        gui = client.gui
        with gui.add_folder("Control"):
            self.control_md = gui.add_markdown(control.label(self.cid))
            self.take = gui.add_button("Take control", icon=viser.Icon.HAND_GRAB)
            self.give = gui.add_button("Release control", icon=viser.Icon.HAND_STOP)
        self._build_view(gui)
        self._build_jack(gui)
        self._build_teach(gui)
        self._build_demos(gui)
        self._build_learn(gui)
        self._build_execute(gui)
        self.scene_md = gui.add_markdown("Scene: …")
        self._wire()

    # -- layout ------------------------------------------------------------------------

    def _c(self, handle: Any) -> Any:
        self._controls.append(handle)
        return handle

    def _build_view(self, gui: Any) -> None:
        with gui.add_folder("View"):
            self.cameras = gui.add_button_group("Camera", tuple(CAMERA_LABELS))
            self.camera_md = gui.add_markdown("camera: overview")
            self.arm = self._c(gui.add_dropdown("Arm", ARM_CHOICES, initial_value="auto"))
            self.arm_md = gui.add_markdown("arm: solid")
            self.legend = gui.add_html(self._display.overlays.legend_html())

    def _build_jack(self, gui: Any) -> None:
        xy, yaw = FIXTURE_XY_MM, FIXTURE_YAW_DEG
        with gui.add_folder("Jack"):
            self.jack_x = self._c(gui.add_number("Jack x [mm]", 0.0, min=-xy, max=xy, step=0.5))
            self.jack_y = self._c(gui.add_number("Jack y [mm]", 0.0, min=-xy, max=xy, step=0.5))
            self.jack_yaw = self._c(
                gui.add_number("Jack yaw [deg]", 0.0, min=-yaw, max=yaw, step=0.5)
            )
            self.jack_move = self._c(gui.add_button("Move jack", icon=viser.Icon.ARROWS_MOVE))
            self.jack_home = self._c(gui.add_button("Default pose", icon=viser.Icon.HOME))
            self.jack_md = gui.add_markdown("jack: …")
        self._jack = (self.jack_x, self.jack_y, self.jack_yaw, self.jack_move, self.jack_home)
        self._jack_ids = {id(h) for h in self._jack}

    def _build_teach(self, gui: Any) -> None:
        st = self._actions.state
        with gui.add_folder("Teach"):
            self.session = self._c(gui.add_dropdown("Session", st.sessions or [st.session]))
            self.scale = self._c(gui.add_slider("Scale", 0.05, 5.0, 0.05, 1.0))
            self.record = self._c(
                gui.add_button("Record", color="red", icon=viser.Icon.PLAYER_RECORD)
            )
            self.stop_rec = self._c(gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP))
            self.rec_md = gui.add_markdown("not recording")
            self.readout = gui.add_markdown("")
            self.drag_md = gui.add_markdown(gui_text.drag_line(None))
            self.plot = gui.add_uplot(
                data=(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)),
                series=(
                    viser.uplot.Series(label="t [s]"),
                    viser.uplot.Series(label="Fx", stroke="#d62728", width=1.5),
                    viser.uplot.Series(label="Fy", stroke="#2ca02c", width=1.5),
                    viser.uplot.Series(label="Fz", stroke="#1f77b4", width=1.5),
                ),
                title="Force on the plug [N], last 10 s",
                scales={
                    "x": viser.uplot.Scale(time=False),
                    # at least +-1 N shown, wider when the force is larger
                    "y": viser.uplot.Scale(
                        range={
                            "min": {"soft": -1.0, "mode": 2, "pad": 0.1},
                            "max": {"soft": 1.0, "mode": 2, "pad": 0.1},
                        }
                    ),
                },
                aspect=1.8,
            )
            self.plot_md = gui.add_markdown("")
            self.reset = self._c(gui.add_button("Reset cell", icon=viser.Icon.HOME))

    def _build_demos(self, gui: Any) -> None:
        with gui.add_folder("Demonstrations"):
            self.table = gui.add_markdown(gui_text.demo_table([]))
            self.demo_pick = self._c(gui.add_dropdown("Demonstration", [_NONE]))
            self.delete = self._c(gui.add_button("Delete", icon=viser.Icon.TRASH))
            self.demo_mode = self._c(gui.add_dropdown("Lines", ("raw", "aligned")))
            self.show = self._c(gui.add_button("Show demonstrations", icon=viser.Icon.EYE))
            self.hide = self._c(gui.add_button("Hide demonstrations", icon=viser.Icon.EYE_OFF))

    def _build_learn(self, gui: Any) -> None:
        with gui.add_folder("Learn"):
            self.learn = self._c(gui.add_button("Learn", color="blue", icon=viser.Icon.BRAIN))
            self.progress = gui.add_progress_bar(0.0, color="blue")
            self.learn_md = gui.add_markdown(self._actions.state.learn_text)
            self.model = self._c(gui.add_dropdown("Model", [_NONE]))
            self.show_ref = self._c(gui.add_button("Show tube", icon=viser.Icon.EYE))
            self.hide_ref = self._c(gui.add_button("Hide tube", icon=viser.Icon.EYE_OFF))
            self.playback = self._c(gui.add_button("Playback", icon=viser.Icon.PLAYER_PLAY))
            self.scrub = self._c(gui.add_slider("Reference t [s]", 0.0, 1.0, 0.01, 0.0))
            self.animate = self._c(gui.add_checkbox("Animate preview plug", False))
            self.preview_md = gui.add_markdown(self._display.preview_line())
            self.field = self._c(gui.add_button("Force field", icon=viser.Icon.ARROWS_MAXIMIZE))
            self.field_md = gui.add_markdown(self._actions.state.field_text)

    def _build_execute(self, gui: Any) -> None:
        with gui.add_folder("Execute"):
            self.dist = self._c(gui.add_dropdown("Disturbance", ("none", "vibration", "shift")))
            self.hz = self._c(gui.add_number("Vibration [Hz]", 1.0, min=0.1, max=5.0, step=0.1))
            self.amp = self._c(gui.add_number("Vibration [mm]", 1.0, min=0.1, max=5.0, step=0.1))
            self.shift = self._c(gui.add_number("Shift [mm]", 2.0, min=-10.0, max=10.0, step=0.5))
            self.execute = self._c(gui.add_button("Execute", color="green", icon=viser.Icon.ROBOT))
            self.stop_run = self._c(gui.add_button("Stop run", icon=viser.Icon.HAND_STOP))
            self.run_md = gui.add_markdown(self._actions.state.run_text)

    # -- callbacks (viser's thread pool) ------------------------------------------------------

    def _wire(self) -> None:
        a = self._actions
        self.take.on_click(lambda e: self._take())
        self.give.on_click(lambda e: self._give())
        self._click(self.record, a.record)
        self._click(self.stop_rec, lambda: self._say("Recorded", a.stop_recording()))
        self._click(self.reset, a.reset)
        self._click(self.delete, lambda: a.delete_demo(self._need(self.demo_pick)))
        self._click(self.show, lambda: a.show_demos(self.demo_mode.value))
        self._click(self.hide, a.hide_demos)
        self._click(self.learn, a.learn)
        self._click(self.show_ref, a.show_reference)
        self._click(self.hide_ref, a.hide_reference)
        self._click(self.playback, a.playback)
        self._click(self.field, a.force_field)
        self._click(
            self.execute,
            lambda: a.execute(self.dist.value, self.hz.value, self.amp.value, self.shift.value),
        )
        self._click(self.stop_run, a.stop_run)
        self._click(
            self.jack_move,
            lambda: self._move_jack(
                float(self.jack_x.value), float(self.jack_y.value), float(self.jack_yaw.value)
            ),
        )
        self._click(self.jack_home, lambda: self._move_jack(0.0, 0.0, 0.0))
        self._changed(self.scale, lambda: a.set_scale(float(self.scale.value)))
        self._changed(self.session, self._pick_session)
        self._changed(self.model, lambda: a.select_model(self._picked(self.model)))
        d = self._display
        self.cameras.on_click(lambda e: self._camera(str(e.target.value)))
        self._changed(self.arm, lambda: d.set_arm(str(self.arm.value)))
        self._changed(self.scrub, lambda: d.scrub(float(self.scrub.value)))
        self._changed(self.animate, lambda: d.animate(bool(self.animate.value)))

    def _camera(self, label: str) -> None:
        name = CAMERA_LABELS[label]
        self.following, self.camera_name = name == "follow", name
        plug = self._actions.st.sim.snapshot().state.tcp_position
        self._run(lambda: self._display.camera(self.client, name, plug))

    def _move_jack(self, x_mm: float, y_mm: float, yaw_deg: float) -> None:
        try:
            self._actions.move_jack(x_mm, y_mm, yaw_deg)
        except Exception as exc:
            self._jack_errors[self.cid] = _error_text(exc)
            raise  # _run shows the notification
        self._jack_errors.pop(self.cid, None)

    def _give(self) -> None:
        self._control.release(self.cid)

    def _take(self) -> None:
        if not self._control.take(self.cid):
            holder = self._control.holder
            self._say("Control is taken", f"{holder or 'someone'} holds it", "yellow")

    def _pick_session(self) -> None:
        self._actions.state.session = str(self.session.value)
        self._actions.state.model_id = None
        self._actions.refresh_lists()

    def _allowed(self, event: Any) -> bool:
        if self._control.has(event.client_id):
            return True
        holder = self._control.holder
        who = holder or "nobody"
        self._say("Watching", f"{who} has control; press Take control when it is free", "yellow")
        return False

    def _click(self, button: Any, fn: Callable[[], Any]) -> None:
        @button.on_click
        def _(event: Any) -> None:
            if self._allowed(event):
                self._run(fn)

    def _changed(self, handle: Any, fn: Callable[[], Any]) -> None:
        @handle.on_update
        def _(event: Any) -> None:
            if event.client is None:  # our own redraw, not the user
                return
            if self._allowed(event):
                self._run(fn)

    def _run(self, fn: Callable[[], Any]) -> None:
        try:
            fn()
        except Exception as exc:  # noqa: BLE001 - shown to the user like a REST error
            self._say("Refused", _error_text(exc), "red")

    def _say(self, title: str, body: str, color: str = "blue") -> None:
        self._notify(self.cid, title, body, color)

    @classmethod
    def _need(cls, dropdown: Any) -> int:
        picked = cls._picked(dropdown)
        if picked is None:
            raise Unprocessable("nothing to pick: the list is empty")
        return picked

    @staticmethod
    def _picked(dropdown: Any) -> int | None:
        value = str(dropdown.value)
        return None if value == _NONE else int(value.rsplit(maxsplit=1)[-1])

    # -- redraw (the view loop) --------------------------------------------------------------

    def _set(self, handle: Any, attr: str, value: Any) -> None:
        key = (id(handle), attr)
        if self._sent.get(key, _NONE) == value:
            return
        self._sent[key] = value
        if attr == "options":
            self._sent.pop((id(handle), "value"), None)  # viser may have reset the value
        setattr(handle, attr, value)

    def refresh(self, snap: Any, drag: Any, scene_text: str) -> None:
        """Redraw from the snapshot, the last drag and the shared view state."""
        mine = self._control.has(self.cid)
        self._set(self.control_md, "content", self._control.label(self.cid))
        self._set(self.take, "disabled", self._control.holder is not None)
        self._set(self.give, "disabled", not mine)
        rec = snap.recording
        busy = snap.mode in BUSY_MODES
        for h in self._controls:
            off = not mine or (h is self.record and rec is not None)
            off = off or (busy and id(h) in self._jack_ids)
            self._set(h, "disabled", off or (h is self.stop_rec and rec is None))
        self._set(self.scale, "value", round(float(snap.scale), 2))
        self._set(self.rec_md, "content", _rec_line(rec))
        self._set(self.readout, "content", gui_text.readout(snap.state, snap.feedback, snap.mode))
        self._set(self.drag_md, "content", gui_text.drag_line(drag))
        st = self._actions.state
        self._set(self.progress, "value", round(100.0 * st.learn_progress, 1))
        self._set(self.learn_md, "content", st.learn_text)
        self._set(self.field_md, "content", st.field_text)
        self._set(self.run_md, "content", st.run_text)
        self._set(self.scene_md, "content", f"Scene: {scene_text}")
        self._view()
        self._jack_view(busy)
        self._lists(st)

    def _view(self) -> None:
        d = self._display
        self._set(self.camera_md, "content", d.camera_line(self.client, self.camera_name))
        self._set(self.arm, "value", d.arm_choice)
        self._set(self.arm_md, "content", f"arm: {d.arm}")
        self._set(self.legend, "content", d.overlays.legend_html())
        if d.preview.shown:
            self._set(self.scrub, "max", round(max(0.01, d.preview.duration), 2))
            self._set(self.scrub, "value", round(d.preview.at, 2))
        self._set(self.animate, "value", d.preview.playing)
        self._set(self.preview_md, "content", d.preview_line())

    def _jack_view(self, busy: bool) -> None:
        pose = self._actions.live_pose()
        for handle, key in zip(self._jack[:3], ("x_mm", "y_mm", "yaw_deg"), strict=True):
            self._set(handle, "value", round(float(pose[key]), 2))
        self._set(
            self.jack_md,
            "content",
            gui_text.jack_panel_line(pose, busy, self._jack_errors.get(self.cid)),
        )

    def _lists(self, st: Any) -> None:
        sessions = tuple(st.sessions or [st.session])
        self._set(self.session, "options", sessions)
        self._set(self.session, "value", st.session)
        self._set(self.table, "content", gui_text.demo_table(st.demos))
        demos = tuple(f"demo {d['id']}" for d in st.demos if not d["recording"]) or (_NONE,)
        self._set(self.demo_pick, "options", demos)
        models = tuple(f"model {m['id']}" for m in st.models) or (_NONE,)
        self._set(self.model, "options", models)
        chosen = f"model {st.model_id}" if st.model_id is not None else _NONE
        self._set(self.model, "value", chosen if chosen in models else models[-1])

    def set_plot(self, data: tuple[np.ndarray, ...]) -> None:
        """New Fx/Fy/Fz traces: (t [s] relative to now, fx, fy, fz [N])."""
        self.plot.data = data
        peak = float(np.sqrt(data[1] ** 2 + data[2] ** 2 + data[3] ** 2).max())
        self._set(self.plot_md, "content", f"plot: {data[0].size} samples · peak |F| {peak:.1f} N")


def _rec_line(rec: dict[str, Any] | None) -> str:
    if rec is None:
        return "not recording"
    return f"● **recording** demonstration {rec['demo_id']}: {rec['duration_s']:.1f} s"
