"""A skill: a learned model at one jack pose, as plain arrays and a header, ready to run.

A :class:`Skill` is what leaves the studio for a robot (``docs/skills.md``): the
reference the cell would execute at that jack pose (:func:`skill_from_reference`,
per control step: position, orientation, their covariance, the expected wrench), a
stiffness schedule derived from the covariance (:func:`stiffness_schedule`), and the
header a robot needs to execute it as the studio does: the task, the frames and
units, the rate, the tool offset (TCP in the flange frame), the admittance gains and
the evaluation's limits and band.

Frames: every array is in the *cell base frame* (robot base at the origin, table top
at z = 0), with the jack at ``jack_origin`` turned by ``jack_yaw`` about base +z.
:meth:`Skill.moved` expresses it at another jack pose (a robot's): positions move
rigidly with the jack, orientations, forces and covariances turn with it. SI units,
quaternions wxyz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sim.cell.fixture import yaw_matrix
from sim.cell.kinematics import R_DOWN, mat_to_quat
from sim.control.admittance import AdmittanceConfig
from sim.control.reference import Reference, quat_to_matrices
from sim.errors import InvalidParameter

__all__ = [
    "FRANKA_ROT_STIFFNESS",
    "FRANKA_TRANS_STIFFNESS",
    "Skill",
    "StiffnessConfig",
    "skill_from_reference",
    "stiffness_schedule",
]

#: Cartesian stiffness the Franka's impedance accepts: translational [N/m] and rotational
#: [N m/rad] (libfranka's ``setCartesianImpedance`` range); the schedule is clipped to it.
FRANKA_TRANS_STIFFNESS = (10.0, 3000.0)
FRANKA_ROT_STIFFNESS = (1.0, 300.0)


@dataclass(frozen=True, kw_only=True)
class StiffnessConfig:
    """How the stiffness schedule follows the reference's covariance.

    Per axis ``i`` and step ``k`` with ``s = sqrt(Sigma_ii(k))`` the position's standard
    deviation: ``K = stiff * min(1, sigma_ref / s)``, clipped to ``[compliant, stiff]``
    and to the Franka's range. Where the demonstrations agree to ``sigma_ref`` or better
    the arm is as stiff as the studio's impedance; where they spread it is compliant in
    proportion, so a tube twice as wide gives half the stiffness.

    Attributes:
        stiff: stiffness where the demonstrations agree [N/m] (the cell's impedance, 800).
        compliant: the least stiffness [N/m].
        sigma_ref: standard deviation up to which the arm stays stiff [m].
        rotational: rotational stiffness, constant [N m/rad] (the cell's 40).
    """

    stiff: float = 800.0
    compliant: float = 300.0
    sigma_ref: float = 0.001
    rotational: float = 40.0

    def __post_init__(self) -> None:
        lo, hi = FRANKA_TRANS_STIFFNESS
        for name in ("stiff", "compliant"):
            v = getattr(self, name)
            if not (math.isfinite(v) and lo <= v <= hi):
                raise InvalidParameter(
                    f"stiffness {name} must be within the Franka's [{lo:g}, {hi:g}] N/m, got {v}"
                )
        if self.compliant > self.stiff:
            raise InvalidParameter(
                f"compliant stiffness {self.compliant} N/m must not exceed stiff {self.stiff} N/m"
            )
        if not (math.isfinite(self.sigma_ref) and 1e-5 <= self.sigma_ref <= 0.05):
            raise InvalidParameter(f"sigma_ref must be within [1e-5, 0.05] m, got {self.sigma_ref}")
        rlo, rhi = FRANKA_ROT_STIFFNESS
        if not (math.isfinite(self.rotational) and rlo <= self.rotational <= rhi):
            raise InvalidParameter(
                f"rotational stiffness must be within [{rlo:g}, {rhi:g}] N m/rad, "
                f"got {self.rotational}"
            )


def stiffness_schedule(position_cov: np.ndarray, config: StiffnessConfig) -> np.ndarray:
    """(m, 3, 3) position covariance [m^2] -> (m, 6) Cartesian stiffness per step:
    translational x, y, z [N/m] then rotational [N m/rad] (:class:`StiffnessConfig`)."""
    sigma = np.sqrt(np.maximum(np.diagonal(position_cov, axis1=1, axis2=2), 0.0))
    ratio = np.minimum(1.0, config.sigma_ref / np.maximum(sigma, 1e-12))
    k = np.clip(config.stiff * ratio, config.compliant, config.stiff)
    k = np.clip(k, *FRANKA_TRANS_STIFFNESS)
    rot = np.full((k.shape[0], 3), np.clip(config.rotational, *FRANKA_ROT_STIFFNESS))
    return np.concatenate([k, rot], axis=1)


@dataclass(frozen=True, kw_only=True)
class Skill:
    """A reference at one jack pose with what a robot needs to execute it.

    Attributes:
        t: (m,) time from 0 [s], uniform at ``1 / rate``.
        position: (m, 3) TCP reference [m]; position_cov: (m, 3, 3) its covariance [m^2].
        orientation: (m, 4) TCP orientation wxyz; ``track_orientation`` False: the
            reference carries none and the run holds the plug pointing down (``R_DOWN``
            turned with the jack), which these rows then hold.
        force: (m, 3) expected force on the plug [N]; force_cov: (m, 3, 3) [N^2].
        stiffness: (m, 6) the stiffness schedule (:func:`stiffness_schedule`).
        task: the assembly task's name. rate: control rate [Hz].
        jack_origin: (3,) the jack frame's origin (mouth centre) [m]; jack_yaw [rad].
        tool_translation: (3,) TCP in the flange frame [m]; tool_quat: (4,) wxyz.
        admittance: the admittance gains; limits: the safety stop's limits as the CLI
            names them (``force_limit_n``, ``amplitude_limit_mm``, ``amplitude_band_mm``);
            play: the part's play across its hole [m] (the band's default width).
        success: ``depth_m``, ``depth_tolerance_m``, ``lateral_tolerance_m``.
        provenance: JSON-ready facts of the model and the export.
    """

    t: np.ndarray
    position: np.ndarray
    position_cov: np.ndarray
    orientation: np.ndarray
    force: np.ndarray
    force_cov: np.ndarray
    stiffness: np.ndarray
    task: str
    rate: float
    jack_origin: np.ndarray
    jack_yaw: float
    tool_translation: np.ndarray
    tool_quat: np.ndarray
    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)
    limits: dict[str, float | None] = field(default_factory=dict)
    play: float = 0.0
    success: dict[str, float] = field(default_factory=dict)
    track_orientation: bool = True
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        m = self.t.shape[0] if self.t.ndim == 1 else 0
        shapes = {
            "position": (m, 3),
            "position_cov": (m, 3, 3),
            "orientation": (m, 4),
            "force": (m, 3),
            "force_cov": (m, 3, 3),
            "stiffness": (m, 6),
            "jack_origin": (3,),
            "tool_translation": (3,),
            "tool_quat": (4,),
        }
        if m < 2:
            raise InvalidParameter("a skill needs a 1-D time array with at least 2 steps")
        for name, shape in shapes.items():
            arr = getattr(self, name)
            if not isinstance(arr, np.ndarray) or arr.shape != shape:
                got = getattr(arr, "shape", type(arr).__name__)
                raise InvalidParameter(f"skill {name} must have shape {shape}, got {got}")
            if not np.all(np.isfinite(arr)):
                raise InvalidParameter(f"skill {name} contains NaN or inf")
        if not (math.isfinite(self.rate) and 10.0 <= self.rate <= 10000.0):
            raise InvalidParameter(f"skill rate must be within [10, 10000] Hz, got {self.rate}")
        if not np.allclose(np.diff(self.t), 1.0 / self.rate, rtol=1e-6, atol=1e-9):
            raise InvalidParameter(f"skill times must be uniform at 1/rate = {1 / self.rate:g} s")
        lo, hi = FRANKA_TRANS_STIFFNESS
        k = self.stiffness[:, :3]
        if np.any(k < lo) or np.any(k > hi):
            raise InvalidParameter(
                f"skill stiffness must be within the Franka's [{lo:g}, {hi:g}] N/m, got "
                f"{k.min():g}..{k.max():g}"
            )
        if not math.isfinite(self.jack_yaw):
            raise InvalidParameter("skill jack_yaw must be finite")
        for name in ("orientation",):
            norm = np.linalg.norm(getattr(self, name), axis=1)
            if np.any(np.abs(norm - 1.0) > 1e-3):
                raise InvalidParameter(f"skill {name} must be unit quaternions wxyz")
        if abs(float(np.linalg.norm(self.tool_quat)) - 1.0) > 1e-3:
            raise InvalidParameter("skill tool_quat must be a unit quaternion wxyz")

    @property
    def dt(self) -> float:
        return 1.0 / self.rate

    def reference(self) -> Reference:
        """The reference these rows are, as the cell executes it (no orientation when the
        skill tracks none)."""
        return Reference(
            t=self.t,
            position=self.position,
            position_cov=self.position_cov,
            force=self.force,
            force_cov=self.force_cov,
            orientation=self.orientation if self.track_orientation else None,
            task=self.task,
        )

    def moved(self, origin: np.ndarray, yaw: float) -> Skill:
        """The skill with its jack at ``origin`` (3,) [m] turned by ``yaw`` [rad] about +z:
        every row moved rigidly with the jack (``p' = R (p - o) + o'``, ``R = Rz(yaw -
        jack_yaw)``), orientations, forces and covariances turned by ``R``."""
        r = yaw_matrix(yaw - self.jack_yaw)
        o = np.asarray(origin, dtype=np.float64)
        rq = mat_to_quat(r)
        return replace(
            self,
            position=(self.position - self.jack_origin) @ r.T + o,
            position_cov=r @ self.position_cov @ r.T,
            orientation=_quat_mul(rq, self.orientation),
            force=self.force @ r.T,
            force_cov=r @ self.force_cov @ r.T,
            jack_origin=o,
            jack_yaw=float(yaw),
        )

    def rotations(self) -> np.ndarray:
        """(m, 3, 3) the orientation rows as rotations ``R_base_tcp``."""
        return quat_to_matrices(self.orientation)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(4,) wxyz times (m, 4) wxyz -> (m, 4): the rotation ``a`` after each of ``b``."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )


def skill_from_reference(
    reference: Reference,
    *,
    jack_origin: np.ndarray,
    jack_yaw: float,
    tool_translation: np.ndarray,
    tool_quat: np.ndarray,
    stiffness: StiffnessConfig | None = None,
    **header: Any,
) -> Skill:
    """The skill of a reference the cell would execute (at its control period), with the
    stiffness schedule of its covariance; ``header`` fills the remaining fields (task,
    admittance, limits, play, success, provenance)."""
    track = reference.orientation is not None
    if reference.orientation is not None:
        quat = reference.orientation
    else:  # the cell holds R_DOWN; say so in every row
        quat = np.repeat(mat_to_quat(R_DOWN)[None, :], reference.t.shape[0], axis=0)
    return Skill(
        t=reference.t,
        position=reference.position,
        position_cov=reference.position_cov,
        orientation=quat,
        force=reference.force,
        force_cov=reference.force_cov,
        stiffness=stiffness_schedule(reference.position_cov, stiffness or StiffnessConfig()),
        rate=1.0 / reference.dt,
        jack_origin=np.asarray(jack_origin, dtype=np.float64),
        jack_yaw=float(jack_yaw),
        tool_translation=np.asarray(tool_translation, dtype=np.float64),
        tool_quat=np.asarray(tool_quat, dtype=np.float64),
        track_orientation=track,
        **header,
    )
