"""Scaled haptic input: a handle (the browser gizmo, a script, REST) drives the TCP target.

Clutching, as with a mouse lifted off the table: on :meth:`HapticMapping.grab`
the mapping remembers the cell's TCP target and the handle position; while
held, every :meth:`HapticMapping.move` sets

.. math::

    p_{target} = p_{target,hold} + s \\, (h - h_{hold})

with the scale ``s`` (large for rough moves, small for fine insertion).
Releasing and grabbing again re-anchors, so the handle can be brought back
without moving the robot. The robot follows the target through the compliant
impedance controller; when it is blocked the target leads and the force grows.

Orientation, optional: a handle that reports its orientation (a unit
quaternion wxyz or a rotation matrix) turns the TCP target with it, unscaled
and clutched like the position:

.. math::

    R_{target} = R_h \\, R_{h,hold}^T \\, R_{target,hold}

(``R_h`` the handle's rotation; it is the identity at a grab without one).
A move without an orientation leaves the orientation target as it is.

Frames and units: handle and target positions are (3,) in the base frame [m]
(the handle's own frame is only ever used through differences, so any fixed
origin works); rotations are ``R_base_*`` (3, 3).

A move while the handle is released raises :class:`HandleNotHeld` and never
moves the robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sim.cell.core import Cell
from sim.cell.targets import as_rotation
from sim.errors import InvalidParameter, SimError

#: Allowed haptic scales (target metres per handle metre).
SCALE_RANGE = (0.05, 5.0)
#: What happens to a target outside :attr:`Cell.WORKSPACE`.
WorkspacePolicy = Literal["clip", "refuse"]


class HandleNotHeld(SimError):
    """A handle move arrived while the handle is released (grab first)."""


def check_scale(scale: object) -> float:
    """``scale`` as a float within :data:`SCALE_RANGE`, else :class:`InvalidParameter`."""
    try:
        s = float(scale)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidParameter(f"haptic scale must be a number, got {scale!r}") from None
    lo, hi = SCALE_RANGE
    if not (np.isfinite(s) and lo <= s <= hi):
        raise InvalidParameter(f"haptic scale must be within [{lo}, {hi}], got {scale!r}")
    return s


def _check_handle(value: object) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameter(f"handle position must be 3 numbers [m], got {value!r}") from None
    if arr.shape != (3,):
        raise InvalidParameter(
            f"handle position must be 3 numbers (x, y, z) [m], got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"handle position must be finite, got {arr.tolist()}")
    return arr


@dataclass(frozen=True, kw_only=True)
class HapticConfig:
    """Parameters of the haptic mapping.

    Attributes:
        scale: initial scale, within :data:`SCALE_RANGE` (target m per handle m).
        workspace: "clip" projects targets outside :attr:`Cell.WORKSPACE` onto
            its box (the :attr:`HapticMapping.clipped` flag says it happened);
            "refuse" raises :class:`InvalidParameter` and leaves the target as it was.
    """

    scale: float = 1.0
    workspace: WorkspacePolicy = "clip"

    def __post_init__(self) -> None:
        check_scale(self.scale)
        if self.workspace not in ("clip", "refuse"):
            raise InvalidParameter(f"workspace must be 'clip' or 'refuse', got {self.workspace!r}")


class HapticMapping:
    """Maps handle positions to TCP targets of one :class:`Cell`, with clutching.

    Example:
        >>> haptic = HapticMapping(cell, HapticConfig(scale=0.1))
        >>> haptic.grab([0.0, 0.0, 0.0])
        >>> haptic.move([0.1, 0.0, 0.0])  # target moves 1 cm along +x
    """

    def __init__(self, cell: Cell, config: HapticConfig | None = None) -> None:
        self.cell = cell
        self.config = config or HapticConfig()
        self._scale = float(self.config.scale)
        self._lo, self._hi = Cell.WORKSPACE
        self._held = False
        self._handle: np.ndarray | None = None
        self._handle_hold = np.zeros(3)
        self._target_hold = np.zeros(3)
        self._r_handle = np.eye(3)  # last handle rotation seen
        self._r_handle_hold = np.eye(3)
        self._r_target_hold = np.eye(3)
        self.clipped = False  #: the last move's target was clipped to the workspace

    # -- properties -------------------------------------------------------

    @property
    def held(self) -> bool:
        return self._held

    @property
    def scale(self) -> float:
        return self._scale

    @property
    def handle(self) -> np.ndarray | None:
        """Last handle position (3,) [m] seen by grab or move, or None."""
        return None if self._handle is None else self._handle.copy()

    @property
    def anchor(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(target at hold, handle at hold), each (3,) [m], while held; else None."""
        if not self._held:
            return None
        return self._target_hold.copy(), self._handle_hold.copy()

    # -- commands ---------------------------------------------------------

    def grab(self, handle: object, orientation: object | None = None) -> None:
        """Hold the handle at ``handle`` (3,) [m], turned by ``orientation`` (a unit
        quaternion wxyz or (3, 3) rotation; None: the identity): anchor it to the
        current TCP target (position and orientation).

        Grabbing while already held re-anchors (harmless, no jump).
        """
        h = _check_handle(handle)
        r = np.eye(3) if orientation is None else as_rotation(orientation, "handle orientation")
        self._handle = h
        self._handle_hold = h.copy()
        self._target_hold = self.cell.target
        self._r_handle = r
        self._r_handle_hold = r.copy()
        self._r_target_hold = self.cell.target_rotation
        self._held = True
        self.clipped = False

    def release(self) -> bool:
        """Let go; the target stays where it is. Returns whether the handle was held."""
        was = self._held
        self._held = False
        return was

    def set_scale(self, scale: object) -> None:
        """New scale within :data:`SCALE_RANGE`, live: while held, re-anchors so the target
        does not jump. A bad value raises :class:`InvalidParameter` and keeps the old scale."""
        s = check_scale(scale)
        if self._held and self._handle is not None:
            self._handle_hold = self._handle.copy()
            self._target_hold = self.cell.target
            self._r_handle_hold = self._r_handle.copy()
            self._r_target_hold = self.cell.target_rotation
        self._scale = s

    def move(self, handle: object, orientation: object | None = None) -> np.ndarray:
        """The handle is at ``handle`` (3,) [m] (turned by ``orientation``, a unit
        quaternion wxyz or (3, 3) rotation, if given): set and return the TCP target (3,) [m].

        Raises:
            HandleNotHeld: the handle is released (call :meth:`grab` first); nothing moves.
            InvalidParameter: the position is not 3 finite numbers, the orientation is
                not a rotation or would tilt the plug too far, or (policy "refuse") the
                target would leave the workspace; the target is unchanged.
        """
        if not self._held:
            raise HandleNotHeld(
                "the handle is not held: grab it first; a move while released "
                "does not move the robot"
            )
        h = _check_handle(handle)
        r_handle, r_target = None, None
        if orientation is not None:
            r_handle = as_rotation(orientation, "handle orientation")
            r_target = r_handle @ self._r_handle_hold.T @ self._r_target_hold
        target = self._target_hold + self._scale * (h - self._handle_hold)
        outside = bool(np.any(target < self._lo) or np.any(target > self._hi))
        if outside and self.config.workspace == "refuse":
            raise InvalidParameter(
                f"handle move would put the target at {target.round(4).tolist()}, outside the "
                f"workspace {self._lo.tolist()}..{self._hi.tolist()} m"
            )
        if outside:
            target = np.minimum(np.maximum(target, self._lo), self._hi)
        self.cell.set_target(target, r_target)
        self.clipped = outside
        self._handle = h
        if r_handle is not None:
            self._r_handle = r_handle
        return target
