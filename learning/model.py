"""The learned model: reference trajectory, expected force, GMM and report.

:class:`LearnedModel` round-trips through plain arrays plus a JSON-able
metadata dict (:meth:`LearnedModel.to_arrays`, :meth:`LearnedModel.metadata`,
:meth:`LearnedModel.from_arrays`), which ``app`` writes as one ``.npz``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from learning.config import LearnConfig
from learning.errors import InvalidConfig, InvalidFrame, InvalidModel
from learning.frames import Frame, Situation
from learning.gmr import GaussianMixture, condition
from learning.tp_model import META_KEY, TaskParameters

__all__ = ["FORMAT", "LearnedModel", "Prediction"]

FloatArray = NDArray[np.float64]

#: Format tag written into the metadata.
FORMAT = "lfd-studio-model/1"

#: Array fields with their per-row shape ("*" is any length).
_ARRAYS: dict[str, tuple[Any, ...]] = {
    "t": (),
    "position": (3,),
    "position_cov": (3, 3),
    "force": (3,),
    "force_cov": (3, 3),
    "gmm_weights": (),
    "gmm_means": (7,),
    "gmm_covariances": (7, 7),
    "aligned_t": (),
    "aligned_position": ("*", 3),
    "aligned_force": ("*", 3),
    "phase_bounds": ("*",),
    "phase_times": ("*",),
    "norm_centre": (),
    "norm_scale": (),
}
_OPTIONAL = {"orientation": (4,), "torque": (3,)}
#: Arrays with one row per reference sample (length of ``t``).
_PER_SAMPLE = ("t", "position", "position_cov", "force", "force_cov", *_OPTIONAL)


class Prediction(NamedTuple):
    """GMR conditioned on query times (q,) [s].

    Attributes:
        position: (q, 3) mean position [m].
        position_cov: (q, 3, 3) its covariance [m²].
        force: (q, 3) expected force [N].
        force_cov: (q, 3, 3) its covariance [N²].
    """

    position: FloatArray
    position_cov: FloatArray
    force: FloatArray
    force_cov: FloatArray


def predict_gmm(gmm: GaussianMixture, t: ArrayLike, chunk: int = 4096) -> Prediction:
    """:class:`Prediction` at times ``t`` (q,) [s] from a 7-D (t, x, y, z, F) GMM."""
    tq = np.asarray(t, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(tq)):
        raise InvalidConfig("query times must be finite numbers [s]")
    means: list[FloatArray] = []
    covs: list[FloatArray] = []
    for s in range(0, max(tq.shape[0], 1), chunk):
        m, c = condition(gmm, tq[s : s + chunk])
        assert c is not None
        means.append(m)
        covs.append(c)
    mean = np.vstack(means)
    cov = np.concatenate(covs)
    return Prediction(mean[:, :3], cov[:, :3, :3], mean[:, 3:], cov[:, 3:, 3:])


def _checked_arrays(arrays: dict[str, Any]) -> dict[str, NDArray[Any]]:
    """The model's arrays by name, shapes and finiteness checked (raises InvalidModel)."""
    missing = [k for k in _ARRAYS if k not in arrays]
    if missing:
        raise InvalidModel(f"model is missing arrays {missing}; it needs {list(_ARRAYS)}")
    a = {k: np.asarray(arrays[k]) for k in (*_ARRAYS, *_OPTIONAL) if k in arrays}
    m = a["t"].shape[0]
    for k, tail in {**_ARRAYS, **_OPTIONAL}.items():
        if k not in a:
            continue
        shape = a[k].shape
        ok = len(shape) == 1 + len(tail) and all(
            w in ("*", s) for w, s in zip(tail, shape[1:], strict=True)
        )
        if k in _PER_SAMPLE:
            ok = ok and shape[0] == m
        if not ok:
            want = ", ".join(["n", *(str(w) for w in tail)])
            raise InvalidModel(f"model array {k} has shape {shape}, expected ({want})")
        if a[k].dtype.kind not in "fiu":
            raise InvalidModel(f"model array {k} has dtype {a[k].dtype}, expected numbers")
        if not np.all(np.isfinite(a[k])):
            raise InvalidModel(f"model array {k} contains NaN or inf")
    return a


@dataclass(frozen=True, kw_only=True, eq=False)
class LearnedModel:
    """Reference trajectory and expected force learned from D demonstrations.

    Attributes:
        t: (m,) times of the reference at the control rate [s], from 0.
        position: (m, 3) reference TCP position, base frame [m].
        position_cov: (m, 3, 3) GMR covariance of the position [m²].
        force: (m, 3) expected contact force, base frame [N].
        force_cov: (m, 3, 3) GMR covariance of the force [N²].
        orientation: (m, 4) mean TCP orientation (wxyz, unit), or None when
            the demonstrations carry none.
        torque: (m, 3) mean contact torque [N m], or None.
        gmm: the mixture over ``[t, x, y, z, Fx, Fy, Fz]`` in SI units.
        config: the :class:`LearnConfig` used.
        reference: index of the reference demonstration.
        aligned_t: (n_ref,) the reference demonstration's times, from 0 [s].
        aligned_position: (D, n_ref, 3) every demonstration warped onto
            ``aligned_t`` [m] (for display).
        aligned_force: (D, n_ref, 3) likewise [N].
        phase_bounds: (D, K+1) phase start sample indices in each raw
            demonstration (last entry: its length).
        phase_times: (D, K+1) the same boundaries as times from each
            demonstration's start [s] (last entry: its duration).
        norm_centre, norm_scale: (6,) channel normalisation used for DTW and
            K-means ([m]*3, [N]*3).
        quality: the quality report (JSON-serialisable).
        timings: seconds per stage ("segmentation", "dtw", "gmm", "gmr").
        assembly_task: the assembly task the demonstrations were taught on (their
            ``meta["task"]``), None where they name none (taught before tasks).
        task: frames and TP-GMM of a task-parameterised model, None for a
            plain one. For a TP model, ``t``, ``position``, ..., ``gmm``,
            ``orientation`` and ``torque`` are the model at ``task.situation``
            (after learning: the reference demonstration's frames; see
            :meth:`at`), ``aligned_*`` are the demonstrations as taught
            (base frame), ``norm_*`` and the quality report are in the
            alignment frame ``task.align``.
    """

    t: FloatArray
    position: FloatArray
    position_cov: FloatArray
    force: FloatArray
    force_cov: FloatArray
    gmm: GaussianMixture
    config: LearnConfig
    reference: int
    aligned_t: FloatArray
    aligned_position: FloatArray
    aligned_force: FloatArray
    phase_bounds: NDArray[np.int64]
    phase_times: FloatArray
    norm_centre: FloatArray
    norm_scale: FloatArray
    quality: dict[str, Any] = field(default_factory=dict[str, Any])
    timings: dict[str, float] = field(default_factory=dict[str, float])
    orientation: FloatArray | None = None
    torque: FloatArray | None = None
    task: TaskParameters | None = None
    assembly_task: str | None = None

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of the task frames, () for a model learned without frames."""
        return () if self.task is None else self.task.names

    @property
    def taught_frames(self) -> list[dict[str, Frame]]:
        """Each demonstration's frames by name ([] for a plain model)."""
        return [] if self.task is None else self.task.taught()

    def _gmm_at(self, frames: Situation | None) -> GaussianMixture:
        if self.task is None:
            if frames:
                raise InvalidFrame(
                    f"this model was learned without frames; got frames {sorted(frames)}, "
                    "call it without frames (or learn with frames=...)"
                )
            return self.gmm
        if frames is None:
            return self.gmm
        return self.task.gmm.in_base(self.task.frames(frames))

    @property
    def duration(self) -> float:
        """Duration of the reference [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def demos(self) -> int:
        """Number of demonstrations D."""
        return int(self.aligned_position.shape[0])

    def predict(self, t: ArrayLike, frames: Situation | None = None) -> Prediction:
        """GMR at arbitrary times ``t`` (q,) [s]: means and 3x3 covariances.

        Args:
            t: (q,) query times [s].
            frames: for a task-parameterised model, the new situation (name ->
                :class:`~learning.frames.Frame`, the names of
                :attr:`frame_names`); None predicts at ``task.situation``, the
                situation of the stored reference arrays. A plain model takes
                None (or an empty mapping).

        Raises:
            InvalidFrame: frames given to a plain model, or names that differ
                from :attr:`frame_names`.
        """
        return predict_gmm(self._gmm_at(frames), t)

    def orientation_at(self, frames: Situation | None = None) -> FloatArray | None:
        """(m, 4) reference orientation (wxyz) on ``t`` at a situation, None when
        the demonstrations carried none: the taught orientation relative to the
        alignment frame, carried by that frame to its new pose. A plain model
        (or ``frames=None``) gives the stored ``orientation``.

        Raises:
            InvalidFrame: as :meth:`predict`.
        """
        self._gmm_at(frames)  # validates the frames
        if self.task is None or frames is None:
            return self.orientation
        return self.task.carried(self.task.frames(frames))[0]

    def at(self, frames: Situation) -> LearnedModel:
        """The model with its reference arrays (``position``, ``position_cov``,
        ``force``, ``force_cov``, ``orientation``, ``torque``, ``gmm``) at a new
        situation, on the same times ``t``; everything else is shared.

        The orientation is the taught one relative to the alignment frame,
        carried by that frame to its new pose (a yaw of the jack turns it by
        the same yaw); the torque rotates likewise.

        Raises:
            InvalidFrame: a plain model, or names that differ from :attr:`frame_names`.
        """
        if self.task is None:
            raise InvalidFrame("this model was learned without frames; it has no situation")
        ordered = self.task.frames(frames)
        gmm = self.task.gmm.in_base(ordered)
        pred = predict_gmm(gmm, self.t)
        orientation, torque = self.task.carried(ordered)
        return replace(
            self,
            position=pred.position,
            position_cov=pred.position_cov,
            force=pred.force,
            force_cov=pred.force_cov,
            gmm=gmm,
            orientation=orientation,
            torque=torque,
            task=self.task.moved_to(ordered),
        )

    def to_arrays(self) -> dict[str, NDArray[Any]]:
        """All arrays by name (see :meth:`from_arrays`)."""
        out: dict[str, NDArray[Any]] = {
            "t": self.t,
            "position": self.position,
            "position_cov": self.position_cov,
            "force": self.force,
            "force_cov": self.force_cov,
            "gmm_weights": self.gmm.weights,
            "gmm_means": self.gmm.means,
            "gmm_covariances": self.gmm.covariances,
            "aligned_t": self.aligned_t,
            "aligned_position": self.aligned_position,
            "aligned_force": self.aligned_force,
            "phase_bounds": self.phase_bounds,
            "phase_times": self.phase_times,
            "norm_centre": self.norm_centre,
            "norm_scale": self.norm_scale,
        }
        if self.orientation is not None:
            out["orientation"] = self.orientation
        if self.torque is not None:
            out["torque"] = self.torque
        if self.task is not None:
            out.update(self.task.to_arrays())
        return out

    def metadata(self) -> dict[str, Any]:
        """JSON-serialisable metadata: format, config, reference, report, timings
        (and ``task_frames`` for a task-parameterised model)."""
        meta: dict[str, Any] = {
            "format": FORMAT,
            "config": self.config.to_dict(),
            "reference": int(self.reference),
            "quality": self.quality,
            "timings": dict(self.timings),
            "samples": int(self.t.shape[0]),
            "duration_s": self.duration,
            "demos": self.demos,
        }
        if self.assembly_task is not None:
            meta["assembly_task"] = self.assembly_task
        if self.task is not None:
            meta[META_KEY] = self.task.metadata()
        return meta

    @classmethod
    def from_arrays(cls, arrays: dict[str, Any], metadata: dict[str, Any]) -> LearnedModel:
        """Rebuild a model from :meth:`to_arrays` and :meth:`metadata` output.

        Raises:
            InvalidModel: a missing or misshapen array, or bad metadata.
        """
        if metadata.get("format") != FORMAT:
            raise InvalidModel(
                f"metadata format is {metadata.get('format')!r}, expected {FORMAT!r}"
            )
        a = _checked_arrays(arrays)
        try:
            config = LearnConfig.from_dict(dict(metadata.get("config", {})))
            reference = int(metadata["reference"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidModel(f"model metadata is incomplete: {exc}") from exc
        f64 = {k: v.astype(np.float64) for k, v in a.items() if k != "phase_bounds"}
        task = None
        if META_KEY in metadata:
            task = TaskParameters.from_arrays(
                arrays,
                metadata[META_KEY],
                samples=a["t"].shape[0],
                components=a["gmm_weights"].shape[0],
            )
        return cls(
            t=f64["t"],
            position=f64["position"],
            position_cov=f64["position_cov"],
            force=f64["force"],
            force_cov=f64["force_cov"],
            gmm=GaussianMixture(
                weights=f64["gmm_weights"],
                means=f64["gmm_means"],
                covariances=f64["gmm_covariances"],
            ),
            config=config,
            reference=reference,
            aligned_t=f64["aligned_t"],
            aligned_position=f64["aligned_position"],
            aligned_force=f64["aligned_force"],
            phase_bounds=a["phase_bounds"].astype(np.int64),
            phase_times=f64["phase_times"],
            norm_centre=f64["norm_centre"],
            norm_scale=f64["norm_scale"],
            quality=dict(metadata.get("quality", {})),
            timings={k: float(v) for k, v in dict(metadata.get("timings", {})).items()},
            orientation=f64.get("orientation"),
            torque=f64.get("torque"),
            task=task,
            assembly_task=_assembly_task(metadata.get("assembly_task")),
        )


def _assembly_task(value: Any) -> str | None:
    if value is None or isinstance(value, str):
        return value
    raise InvalidModel(f"model metadata assembly_task must be a name, got {value!r}")
