"""The 3-D force-field dry run: is a reference safe before the robot moves?

The field around a reference has two parts (base frame, SI units):

- **attraction** toward the reference tube: at a point ``x`` whose nearest
  reference sample is ``mu_j`` with position covariance ``Sigma_j``,
  ``F_att = -k_j (x - mu_j)`` with ``k_j = k_max * s0^2 / (s0^2 + tr(Sigma_j)/3)``:
  stiff where the demonstrations agreed (small covariance), soft where they
  did not;
- **repulsion** from the fixture's surfaces (the jack's walls, lip, chamfer,
  floor and top plate, read from the MuJoCo model as oriented boxes where the
  cell's jack stands now, at its pose with the slide at 0): with
  ``d`` the signed distance of the plug's surface to the nearest solid,
  ``F_rep = k_rep * (d0 - d) * n`` for ``d < d0`` along the outward normal.

The dry run moves the plug along the reference through the field,
quasi-statically: at each sample the plug sits where attraction and
repulsion balance (one linearised step from the reference sample), giving
the clearance and the predicted contact force along the path. A reference
whose plug would penetrate a surface by more than ``penetration_tol`` or
whose predicted force exceeds ``force_limit`` is unsafe, with the reason.
The plug is taken aligned with the jack (turned by the jack's yaw), as the
controller holds it when it enters.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.cell.core import Cell
from sim.control.reference import Reference
from sim.errors import InvalidParameter, UnsafeReference
from sim.execution._field_kernel import box_union_sdf


@dataclass(frozen=True, kw_only=True)
class FieldConfig:
    """Parameters of the field and of the verdict."""

    k_max: float = 800.0  # attraction stiffness where the tube is tight [N/m]
    sigma0: float = 0.001  # covariance scale [m]
    k_rep: float = 5000.0  # repulsion stiffness [N/m]
    d0: float = 0.00015  # repulsion range outside the surfaces (below the 0.2 mm clearance) [m]
    penetration_tol: float = 0.0005  # allowed plug penetration (contact sink) [m]
    force_limit: float = 25.0  # largest acceptable predicted force [N]
    stride: float = 0.01  # dry-run sampling period along the reference [s]

    def __post_init__(self) -> None:
        for name in ("k_max", "sigma0", "k_rep", "d0", "penetration_tol", "force_limit", "stride"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidParameter(f"{name} must be a positive number, got {v}")


@dataclass(frozen=True, kw_only=True)
class DryRun:
    """Verdict of the dry run.

    Attributes:
        safe: True when the reference may be executed.
        reasons: why it is unsafe (empty when safe).
        t: (n,) sample times [s]; path: (n, 3) the plug's quasi-static path [m].
        clearance: (n,) signed distance plug-to-fixture along the path [m].
        force: (n, 3) predicted repulsion force on the plug [N].
        min_clearance: [m]; max_force: [N]; nearest_surface: geom name at min clearance.
    """

    safe: bool
    reasons: list[str]
    t: np.ndarray
    path: np.ndarray
    clearance: np.ndarray
    force: np.ndarray
    min_clearance: float
    max_force: float
    nearest_surface: str

    def summary(self) -> dict[str, object]:
        return {
            "safe": self.safe,
            "reasons": self.reasons,
            "min_clearance_mm": round(self.min_clearance * 1e3, 4),
            "max_predicted_force_n": round(self.max_force, 3),
            "nearest_surface": self.nearest_surface,
        }

    def raise_if_unsafe(self) -> None:
        if not self.safe:
            raise UnsafeReference("; ".join(self.reasons))


def _plug_points(cell: Cell) -> np.ndarray:
    """(p, 3) sample points on the part's surface relative to the TCP (tip) [m], base
    axes, for the insertion pose aligned with the hole (part axis down, turned by the
    jack's yaw): its tip face (inside its chamfer) and its sides from the chamfer's top
    up to the hole's depth, a box's on a 5 x 5 grid, a cylinder's on 16 points around.
    A latch tab is left out: it is meant to be pressed in."""
    g = cell.geometry
    hx, hy, c = g.plug_width / 2, g.plug_height / 2, g.plug_chamfer
    if g.plug_shape == "cylinder":
        a = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        rim = hx * np.column_stack([np.cos(a), np.sin(a)])
        tip = rim * (hx - c) / hx
        face = np.concatenate([tip, 0.5 * tip[::2], np.zeros((1, 2))])
    else:
        xs, ys = np.linspace(-hx, hx, 5), np.linspace(-hy, hy, 5)
        rim = np.array([(x, y) for x in xs for y in ys if abs(x) == hx or abs(y) == hy])
        gx, gy = np.meshgrid(np.linspace(c - hx, hx - c, 5), np.linspace(c - hy, hy - c, 5))
        face = np.column_stack([gx.ravel(), gy.ravel()])
    bottom = np.column_stack([face, np.zeros(len(face))])
    heights = np.linspace(c, g.depth + 0.003, 10)[1:]  # from the chamfer's top (c may be 0)
    sides = np.concatenate([np.column_stack([rim, np.full(len(rim), h)]) for h in heights])
    pts = np.concatenate([bottom, sides])  # +z up from the tip (plug points down)
    return pts @ cell.jack_frame().rotation.T


class ForceField:
    """The field of one reference in one cell (the jack at its current pose, slide at 0)."""

    def __init__(self, cell: Cell, reference: Reference, config: FieldConfig | None = None):
        self.config = config or FieldConfig()
        self.ref = reference
        m = cell.model
        d = mujoco.MjData(m)
        d.qpos[:] = cell.data.qpos
        d.qpos[m.jnt_qposadr[m.joint("fixture_slide").id]] = 0.0
        mujoco.mj_kinematics(m, d)
        ids = [
            i
            for i in range(m.ngeom)
            if (m.geom(i).name.startswith("jack_") or m.geom(i).name == "fixture_base")
            and m.geom_type[i] == mujoco.mjtGeom.mjGEOM_BOX
        ]
        self.names = [m.geom(i).name for i in ids]
        self._c = d.geom_xpos[ids].copy()  # (b, 3) centres
        self._r = d.geom_xmat[ids].reshape(-1, 3, 3).copy()  # (b, 3, 3) R_base_box
        self._h = m.geom_size[ids].copy()  # (b, 3) half sizes
        self._pts = _plug_points(cell)
        self._jack_x = cell.jack_frame().rotation[:, 0]  # (3,) the jack's x axis
        cfg = self.config
        tr = np.trace(reference.position_cov, axis1=1, axis2=2) / 3.0
        self._k = cfg.k_max * cfg.sigma0**2 / (cfg.sigma0**2 + np.maximum(tr, 0.0))

    # -- geometry -----------------------------------------------------------

    def signed_distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n,) signed distance of points (n, 3) to the union of fixture solids [m]
        (negative inside) and (n,) the index of the nearest solid."""
        pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        sd = np.empty(pts.shape[0])
        box = np.empty(pts.shape[0], dtype=np.int64)
        box_union_sdf(pts, self._c, self._r, self._h, sd, box)
        return sd, box

    def _plug_clearance(self, tcp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For TCP positions (n, 3): clearance (n,), nearest solid (n,), and the
        repulsion force (n, 3) from the plug's deepest point."""
        n = tcp.shape[0]
        pts = (tcp[:, None, :] + self._pts[None]).reshape(-1, 3)
        sd, j = self.signed_distance(pts)
        sd = sd.reshape(n, -1)
        worst = np.argmin(sd, axis=1)
        clear = sd[np.arange(n), worst]
        near = j.reshape(n, -1)[np.arange(n), worst]
        p = pts.reshape(n, -1, 3)[np.arange(n), worst]
        normal = self._normal(p)
        cfg = self.config
        mag = cfg.k_rep * np.maximum(cfg.d0 - clear, 0.0)
        return clear, near, normal * mag[:, None]

    def _normal(self, p: np.ndarray, eps: float = 1e-5) -> np.ndarray:
        grads = []
        for ax in range(3):
            dp = np.zeros(3)
            dp[ax] = eps
            grads.append(
                (self.signed_distance(p + dp)[0] - self.signed_distance(p - dp)[0]) / (2 * eps)
            )
        g = np.stack(grads, axis=1)
        return g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)

    def _box_gap(self, tcp: np.ndarray) -> np.ndarray:
        """(n,) distance between the plug's bounding box at each TCP (n, 3) and the
        bounding box of all fixture solids [m] (0 when they overlap)."""
        corners = np.abs(self._r) @ self._h[:, :, None]  # (b, 3, 1) half extents in base
        lo = (self._c - corners[:, :, 0]).min(axis=0)
        hi = (self._c + corners[:, :, 0]).max(axis=0)
        plo = tcp + self._pts.min(axis=0)
        phi = tcp + self._pts.max(axis=0)
        gap = np.maximum(np.maximum(lo - phi, plo - hi), 0.0)
        return np.linalg.norm(gap, axis=1)

    # -- field and dry run --------------------------------------------------

    def field(self, points: np.ndarray) -> np.ndarray:
        """Field force (n, 3) [N] on a plug whose TCP is at each of ``points`` (n, 3)."""
        dist = np.linalg.norm(points[:, None, :] - self.ref.position[None, ::10], axis=2)
        j = np.argmin(dist, axis=1) * 10
        att = -self._k[j, None] * (points - self.ref.position[j])
        return att + self._plug_clearance(points)[2]

    def grid(self, n: int = 9, half: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
        """Field on an ``n`` x ``n`` vertical slice (the jack's xz plane through the
        reference's end) around the reference's end: points (n*n, 3) [m] and forces
        (n*n, 3) [N]."""
        end = self.ref.position[-1]
        us = np.linspace(-half, half, n)
        zs = np.linspace(end[2] - 0.005, end[2] + 2 * half, n)
        gu, gz = np.meshgrid(us, zs)
        pts = end + gu.ravel()[:, None] * self._jack_x
        pts[:, 2] = gz.ravel()
        return pts, self.field(pts)

    def dry_run(self) -> DryRun:
        cfg, ref = self.config, self.ref
        step = max(1, round(cfg.stride / ref.dt))
        idx = np.arange(0, ref.t.shape[0], step)
        if idx[-1] != ref.t.shape[0] - 1:
            idx = np.append(idx, ref.t.shape[0] - 1)
        mu = ref.position[idx]
        # Far from the fixture (the plug's box more than 5 mm from the solids' bounding
        # box) nothing pushes: the box distance stands in for the clearance there.
        far = self._box_gap(mu)
        close = far < 0.005
        path = mu.copy()
        clear, near, force = far.copy(), np.zeros(len(idx), dtype=np.int64), np.zeros((len(idx), 3))
        if np.any(close):
            _, _, f_rep = self._plug_clearance(mu[close])
            # One linearised step: the plug settles where the attraction (k) and the
            # surface's repulsion (k_rep) balance.
            path[close] = mu[close] + f_rep / (self._k[idx[close], None] + cfg.k_rep)
            clear[close], near[close], force[close] = self._plug_clearance(path[close])
        i = int(np.argmin(clear))
        fmag = np.linalg.norm(force, axis=1)
        reasons = []
        bad = np.flatnonzero(clear < -cfg.penetration_tol)
        if bad.size:
            j = int(bad[0])
            reasons.append(
                f"the plug would penetrate {self.names[near[j]]} by {-clear[j] * 1e3:.2f} mm at "
                f"t = {ref.t[idx[j]]:.2f} s (allowed {cfg.penetration_tol * 1e3:g} mm); deepest "
                f"{-clear[i] * 1e3:.2f} mm into {self.names[near[i]]} at t = {ref.t[idx[i]]:.2f} s"
            )
        k = int(np.argmax(fmag))
        if fmag[k] > cfg.force_limit:
            reasons.append(
                f"predicted force {fmag[k]:.1f} N at t = {ref.t[idx[k]]:.2f} s exceeds "
                f"{cfg.force_limit:g} N"
            )
        return DryRun(
            safe=not reasons,
            reasons=reasons,
            t=ref.t[idx],
            path=path,
            clearance=clear,
            force=force,
            min_clearance=float(clear[i]),
            max_force=float(fmag.max()),
            nearest_surface=self.names[near[i]],
        )
