"""Helpers of :func:`learning.learn` for demonstrations taught with frames.

Each demonstration's situation (name -> :class:`~learning.frames.Frame`) is
validated once; its signals ``[x, y, z, Fx, Fy, Fz]`` are then seen from each
frame (positions relative to the frame, forces in its axes), and its
orientation and torque relative to the alignment frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from learning.errors import InvalidFrame
from learning.frames import Frame, Situation, checked_situation, quat_mul

__all__ = ["TaskFrames", "checked_frames", "local_orientation", "local_signals"]

FloatArray = NDArray[np.float64]

#: The alignment frame when the caller names none and a frame has this name.
DEFAULT_ALIGN = "jack"


class TaskFrames(NamedTuple):
    """Validated frames of D demonstrations.

    Attributes:
        names: (P,) frame names, in the first demonstration's order.
        align: name of the frame the demonstrations are aligned in.
        per_demo: D lists of P frames (order of ``names``).
    """

    names: tuple[str, ...]
    align: str
    per_demo: list[list[Frame]]

    @property
    def align_index(self) -> int:
        """Index of :attr:`align` in :attr:`names`."""
        return self.names.index(self.align)

    def rotations(self) -> FloatArray:
        """(D, P, 3, 3) frame rotations."""
        return np.array([[f.rotation for f in fs] for fs in self.per_demo])

    def origins(self) -> FloatArray:
        """(D, P, 3) frame origins [m]."""
        return np.array([[f.origin for f in fs] for fs in self.per_demo])


def checked_frames(frames: Any, demos: int, align: str | None) -> TaskFrames:
    """Validate one situation per demonstration, all with the same frame names.

    Args:
        frames: a sequence of D mappings name -> Frame.
        demos: number of demonstrations D.
        align: the alignment frame's name; None for "jack" when there is one,
            else the last frame.

    Raises:
        InvalidFrame: wrong count, differing names, a non-Frame value, an
            unknown ``align``; the message says what is allowed.
    """
    if isinstance(frames, str | bytes) or not isinstance(frames, Sequence):
        raise InvalidFrame(
            f"frames must be a sequence with one mapping name -> Frame per demonstration, "
            f"got {type(frames).__name__}"
        )
    seq: Sequence[Situation] = frames  # pyright: ignore[reportUnknownVariableType]
    if len(seq) != demos:
        raise InvalidFrame(f"frames has {len(seq)} entries; need one per demonstration ({demos})")
    first = seq[0]
    if not hasattr(first, "keys") or len(first) == 0:
        raise InvalidFrame("frames[0] must be a non-empty mapping of frame name to Frame")
    names = tuple(str(k) for k in first)
    per_demo = [checked_situation(s, names, what=f"frames[{d}]") for d, s in enumerate(seq)]
    if align is None:
        align = DEFAULT_ALIGN if DEFAULT_ALIGN in names else names[-1]
    if align not in names:
        raise InvalidFrame(f"align_frame {align!r} is not one of the frames {list(names)}")
    return TaskFrames(names=names, align=align, per_demo=per_demo)


def local_signals(signals: FloatArray, frame: Frame) -> FloatArray:
    """(n, 6) base-frame ``[position [m], force [N]]`` -> the same seen from ``frame``."""
    return np.hstack([frame.to_local(signals[:, :3]), frame.rotate_to_local(signals[:, 3:])])


def local_orientation(q: FloatArray, frame: Frame) -> FloatArray:
    """(n, 4) base-frame orientations (wxyz) -> relative to ``frame``: ``q_f^* ⊗ q``."""
    conj = frame.quaternion * np.array([1.0, -1.0, -1.0, -1.0])
    return quat_mul(conj, q)
