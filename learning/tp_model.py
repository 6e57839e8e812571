"""The task-parameter part of a :class:`~learning.model.LearnedModel`.

A model learned with frames carries a :class:`TaskParameters`: the frame
names, the frame used for alignment (and that the orientation follows), the
TP-GMM, the frames every demonstration was taught at, and the situation at
which the model's plain reference arrays were computed.

Stored arrays (all float64; P frames, K components, D demonstrations,
m reference samples):

* ``tp_weights`` (K,), ``tp_means`` (P, K, 7), ``tp_covariances`` (P, K, 7, 7):
  the TP-GMM, each frame's view ``[t [s], position in the frame [m], force in
  the frame's axes [N]]``.
* ``tp_taught_rotations`` (D, P, 3, 3), ``tp_taught_origins`` (D, P, 3) [m]:
  each demonstration's frames in the base frame.
* ``tp_situation_rotations`` (P, 3, 3), ``tp_situation_origins`` (P, 3) [m]:
  the frames at which the model's ``position``, ``force``, ``gmm``, ... are.
* optional ``tp_orientation`` (m, 4) wxyz and ``tp_torque`` (m, 3) [N m]:
  the reference orientation and torque in the alignment frame's axes.

Metadata: ``"task_frames": {"names": [...], "align": name}``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from learning.errors import InvalidFrame, InvalidModel
from learning.frames import Frame, Situation, checked_situation, quat_mul
from learning.tp import TaskGMM

__all__ = ["TaskParameters"]

FloatArray = NDArray[np.float64]

#: Metadata key of a task-parameterised model.
META_KEY = "task_frames"


@dataclass(frozen=True, kw_only=True, eq=False)
class TaskParameters:
    """Frames and TP-GMM of a task-parameterised model.

    Attributes:
        names: (P,) frame names, in the order of the TP-GMM's first axis.
        align: the frame the demonstrations were aligned in; the reference
            orientation and torque follow it.
        gmm: the TP-GMM (:class:`~learning.tp.TaskGMM`).
        taught_rotations: (D, P, 3, 3) every demonstration's frame rotations.
        taught_origins: (D, P, 3) their origins, base frame [m].
        situation: (P,) frames at which the model's stored reference arrays
            were computed (at learning: the reference demonstration's).
        orientation: (m, 4) reference orientation relative to the ``align``
            frame (wxyz), or None.
        torque: (m, 3) mean contact torque in the ``align`` frame's axes
            [N m], or None.
    """

    names: tuple[str, ...]
    align: str
    gmm: TaskGMM
    taught_rotations: FloatArray
    taught_origins: FloatArray
    situation: tuple[Frame, ...]
    orientation: FloatArray | None = None
    torque: FloatArray | None = None

    def frames(self, frames: Situation | None, *, what: str = "frames") -> list[Frame]:
        """Frames of a situation in model order; None gives :attr:`situation`.

        Raises:
            InvalidFrame: names differ from :attr:`names` or a value is not a Frame.
        """
        if frames is None:
            return list(self.situation)
        return checked_situation(frames, self.names, what=what)

    def taught(self) -> list[dict[str, Frame]]:
        """Each demonstration's frames by name."""
        return [
            {n: Frame(rotation=r[j], origin=o[j]) for j, n in enumerate(self.names)}
            for r, o in zip(self.taught_rotations, self.taught_origins, strict=True)
        ]

    def carried(self, frames: Sequence[Frame]) -> tuple[FloatArray | None, FloatArray | None]:
        """Reference orientation (m, 4) wxyz and torque (m, 3) [N m] in the base
        frame at a situation (frames in model order)."""
        f = frames[self.names.index(self.align)]
        q = None if self.orientation is None else quat_mul(f.quaternion, self.orientation)
        tau = None if self.torque is None else f.rotate_to_base(self.torque)
        return q, tau

    def moved_to(self, frames: Sequence[Frame]) -> TaskParameters:
        """A copy whose :attr:`situation` is ``frames`` (model order)."""
        return TaskParameters(
            names=self.names,
            align=self.align,
            gmm=self.gmm,
            taught_rotations=self.taught_rotations,
            taught_origins=self.taught_origins,
            situation=tuple(frames),
            orientation=self.orientation,
            torque=self.torque,
        )

    def to_arrays(self) -> dict[str, NDArray[Any]]:
        """The ``tp_*`` arrays (see the module docstring)."""
        out: dict[str, NDArray[Any]] = {
            "tp_weights": self.gmm.weights,
            "tp_means": self.gmm.means,
            "tp_covariances": self.gmm.covariances,
            "tp_taught_rotations": self.taught_rotations,
            "tp_taught_origins": self.taught_origins,
            "tp_situation_rotations": np.stack([f.rotation for f in self.situation]),
            "tp_situation_origins": np.stack([f.origin for f in self.situation]),
        }
        if self.orientation is not None:
            out["tp_orientation"] = self.orientation
        if self.torque is not None:
            out["tp_torque"] = self.torque
        return out

    def metadata(self) -> dict[str, Any]:
        """JSON-serialisable ``{"names": [...], "align": name}``."""
        return {"names": list(self.names), "align": self.align}

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, Any], meta: Any, *, samples: int, components: int
    ) -> TaskParameters:
        """Inverse of :meth:`to_arrays` / :meth:`metadata`; ``samples`` m and
        ``components`` K are the plain model's, checked against the arrays.

        Raises:
            InvalidModel: missing or misshapen arrays, bad names or frames.
        """
        if not isinstance(meta, dict):
            raise InvalidModel(f"metadata {META_KEY!r} must be an object with names and align")
        m: dict[str, Any] = meta  # pyright: ignore[reportUnknownVariableType]
        names_raw: Any = m.get("names")
        if not isinstance(names_raw, list) or not names_raw:
            raise InvalidModel(f"metadata {META_KEY}.names must be a non-empty list of names")
        names = tuple(str(n) for n in names_raw)  # pyright: ignore[reportUnknownVariableType, reportUnknownArgumentType]
        align = str(m.get("align"))
        if len(set(names)) != len(names) or align not in names:
            raise InvalidModel(f"frame names {list(names)} must be distinct and include {align!r}")
        P, K = len(names), components
        demos = np.asarray(arrays.get("tp_taught_origins", np.zeros((0,)))).shape[0]
        shapes: dict[str, tuple[int, ...]] = {
            "tp_weights": (K,),
            "tp_means": (P, K, 7),
            "tp_covariances": (P, K, 7, 7),
            "tp_taught_rotations": (demos, P, 3, 3),
            "tp_taught_origins": (demos, P, 3),
            "tp_situation_rotations": (P, 3, 3),
            "tp_situation_origins": (P, 3),
        }
        optional = {"tp_orientation": (samples, 4), "tp_torque": (samples, 3)}
        a: dict[str, FloatArray] = {}
        for k, shape in {**shapes, **optional}.items():
            if k not in arrays:
                if k in optional:
                    continue
                raise InvalidModel(f"task-parameterised model is missing array {k}")
            v = np.asarray(arrays[k])
            if v.shape != shape or v.dtype.kind not in "fiu" or not np.all(np.isfinite(v)):
                raise InvalidModel(f"model array {k} must be finite numbers of shape {shape}")
            a[k] = v.astype(np.float64)
        try:
            situation = tuple(
                Frame(rotation=r, origin=o)
                for r, o in zip(a["tp_situation_rotations"], a["tp_situation_origins"], strict=True)
            )
            for r, o in zip(a["tp_taught_rotations"], a["tp_taught_origins"], strict=True):
                _ = [Frame(rotation=r[j], origin=o[j]) for j in range(P)]
        except InvalidFrame as exc:
            raise InvalidModel(f"model frames are invalid: {exc}") from exc
        return cls(
            names=names,
            align=align,
            gmm=TaskGMM(
                weights=a["tp_weights"], means=a["tp_means"], covariances=a["tp_covariances"]
            ),  # fmt: skip
            taught_rotations=a["tp_taught_rotations"],
            taught_origins=a["tp_taught_origins"],
            situation=situation,
            orientation=a.get("tp_orientation"),
            torque=a.get("tp_torque"),
        )
