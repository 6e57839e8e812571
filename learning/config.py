"""Parameters of :func:`learning.learn`, with the paper's values as defaults."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

from learning.errors import InvalidConfig

__all__ = ["LearnConfig"]


def _whole(name: str, value: Any, low: int, *, optional: bool = False) -> None:
    if optional and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        allowed = f"a whole number >= {low}" + (" or None" if optional else "")
        raise InvalidConfig(f"{name} must be {allowed}, got {value!r}")


def _positive(name: str, value: Any) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (math.isfinite(value) and value > 0)
    ):
        raise InvalidConfig(f"{name} must be a positive finite number, got {value!r}")


def _non_negative(name: str, value: Any) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (math.isfinite(value) and value >= 0)
    ):
        raise InvalidConfig(f"{name} must be a finite number >= 0, got {value!r}")


@dataclass(frozen=True, kw_only=True)
class LearnConfig:
    """How to learn a reference from demonstrations.

    Attributes:
        clusters: K-means clusters = phases of SMMD-DTW (paper: 10).
        components: Gaussian components of the GMM (paper: 12).
        reference: index of the reference demonstration, None for the medoid
            (smallest summed DTW distance to the others).
        band: Sakoe-Chiba half-width per DTW [samples], None for none.
        control_rate: rate of the output reference trajectory [Hz].
        seed: random state of K-means and the GMM initialisation.
        reg_covar: GMM covariance regularisation, in standardised units
            (each of t, x, y, z, Fx, Fy, Fz has variance 1).
        time_weight: weight of the standardised time-fraction feature in
            K-means; 2 makes clusters follow the task's progress (there is one
            time feature against six position/force channels).
        method: "smmd" (phase-wise DTW) or "whole" (whole-sequence DTW).
        gmm_init: "path" (default): the components start on K runs of equal
            path length of the mean aligned position, so fast motions get as
            many Gaussians as slow ones, then seeded EM refines them; or
            "kmeans" (scikit-learn's seeded k-means). On the scripted
            insertions "path" keeps the reference within 0.2 mm of the region
            the demonstrations sweep (k-means: up to 1 mm) and ends it on the
            jack's floor (k-means: 1 mm below it, the last Gaussian blending
            the final descent with the hold).
            Or "time": K runs of equal duration of the reference.
        tp_gmm_init: the same choice for a task-parameterised model with two
            or more frames (one frame is the plain GMM: ``gmm_init``), "time" by
            default (as pbdlib's TP-GMM): with frames, path-length runs leave
            the slow insertion and dwell to one or two components (on the
            synthetic taught-at-3-poses insertions the reference then stops
            4-5 mm short of full depth; equal-time runs: under 0.1 mm).
        gmm_max_samples: the GMM is fitted on at most this many aligned
            samples (a uniform stride over time), None for all.
        max_iter: EM iteration limit.
        workers: DTW threads, None for the CPU count.
    """

    clusters: int = 10
    components: int = 12
    reference: int | None = None
    band: int | None = None
    control_rate: float = 1000.0
    seed: int = 0
    reg_covar: float = 1e-4
    time_weight: float = 2.0
    method: Literal["smmd", "whole"] = "smmd"
    gmm_init: Literal["kmeans", "path", "time"] = "path"
    tp_gmm_init: Literal["kmeans", "path", "time"] = "time"
    gmm_max_samples: int | None = 40_000
    max_iter: int = 200
    workers: int | None = None

    def __post_init__(self) -> None:
        _whole("clusters", self.clusters, 1)
        _whole("components", self.components, 1)
        _whole("reference", self.reference, 0, optional=True)
        _whole("band", self.band, 0, optional=True)
        _positive("control_rate", self.control_rate)
        _whole("seed", self.seed, 0)
        _positive("reg_covar", self.reg_covar)
        _non_negative("time_weight", self.time_weight)
        if self.method not in ("smmd", "whole"):
            raise InvalidConfig(f"method must be 'smmd' or 'whole', got {self.method!r}")
        for name in ("gmm_init", "tp_gmm_init"):
            if getattr(self, name) not in ("kmeans", "path", "time"):
                raise InvalidConfig(
                    f"{name} must be 'path', 'time' or 'kmeans', got {getattr(self, name)!r}"
                )
        _whole("gmm_max_samples", self.gmm_max_samples, 1, optional=True)
        _whole("max_iter", self.max_iter, 1)
        _whole("workers", self.workers, 1, optional=True)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable values."""
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> LearnConfig:
        """Inverse of :meth:`to_dict`; unknown keys are ignored."""
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in known})
