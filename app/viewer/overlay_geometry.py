"""Pure geometry of the 3-D overlays (numpy only: no viser, no MuJoCo).

Everything is in the base frame (z up) in SI units: positions and lengths in
m, forces in N. Colours are ``uint8`` RGB. The functions turn learned and
recorded arrays into the batched primitives the view draws: one ellipsoid
pose per tube sample, one segment per polyline step, one (start, end) pair
per arrow.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DEMO_PALETTE",
    "FORCE_RAMP",
    "LEVEL_COLORS",
    "arrow_points",
    "decimate",
    "force_colors",
    "hex_color",
    "ellipsoid_poses",
    "matrix_to_wxyz",
    "polyline_segments",
    "unit_sphere",
]

#: Colour of each force severity level (:data:`sim.teaching.feedback.LEVELS`).
LEVEL_COLORS: dict[str, tuple[int, int, int]] = {
    "ok": (40, 170, 90),
    "caution": (240, 160, 0),
    "limit": (220, 40, 40),
}
#: One colour per demonstration (cycled): a qualitative palette.
DEMO_PALETTE = np.array(
    [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ],
    dtype=np.uint8,
)


#: The tube's colour ramp for the expected force's magnitude, low to high: blue, cyan,
#: yellow, red (saturated, so the tube stands out from the grey cell).
FORCE_RAMP = np.array([(30, 80, 235), (0, 200, 220), (245, 205, 0), (230, 30, 30)], np.uint8)


def force_colors(magnitude: np.ndarray, top: float) -> np.ndarray:
    """Colours (n, 3) uint8 of magnitudes (n,) [N] on :data:`FORCE_RAMP` from 0 to
    ``top`` [N] (clamped; ``top`` <= 0 gives the ramp's first colour)."""
    m = np.asarray(magnitude, dtype=float).reshape(-1)
    x = np.clip(m / top, 0.0, 1.0) if top > 0 else np.zeros_like(m)
    stops = np.linspace(0.0, 1.0, len(FORCE_RAMP))
    ramp = FORCE_RAMP.astype(float)
    out = np.stack([np.interp(x, stops, ramp[:, k]) for k in range(3)], axis=1)
    return out.round().astype(np.uint8)


def hex_color(rgb: np.ndarray | tuple[int, int, int]) -> str:
    """``#rrggbb`` of an RGB triple (0-255)."""
    r, g, b = (int(v) for v in np.asarray(rgb).reshape(3))
    return f"#{r:02x}{g:02x}{b:02x}"


def decimate(n: int, at_most: int) -> np.ndarray:
    """Indices (k,) of ``at_most`` or fewer evenly spaced samples of ``n``, first and
    last included (all of them when ``n <= at_most``)."""
    if n <= 0:
        return np.zeros(0, dtype=np.int64)
    if n <= at_most:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max(2, at_most)).round().astype(np.int64))


def unit_sphere(rings: int = 8, segments: int = 14) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radius 1: vertices (V, 3) float32, faces (F, 3) uint32 (outward)."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]  # polar angles without the poles
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack(
        [
            st * np.cos(phi)[None],
            st * np.sin(phi)[None],
            np.broadcast_to(ct, (rings - 1, segments)),
        ],
        axis=2,
    ).reshape(-1, 3)
    verts = np.concatenate([[[0.0, 0.0, 1.0]], ring, [[0.0, 0.0, -1.0]]])
    top, bottom = 0, verts.shape[0] - 1
    faces: list[tuple[int, int, int]] = []
    for j in range(segments):
        k = (j + 1) % segments
        faces.append((top, 1 + j, 1 + k))
        last = 1 + (rings - 2) * segments
        faces.append((bottom, last + k, last + j))
    for i in range(rings - 2):
        a, b = 1 + i * segments, 1 + (i + 1) * segments
        for j in range(segments):
            k = (j + 1) % segments
            faces.append((a + j, b + j, b + k))
            faces.append((a + j, b + k, a + k))
    return verts.astype(np.float32), np.array(faces, dtype=np.uint32)


def matrix_to_wxyz(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4) wxyz of proper rotation matrices (n, 3, 3) (Shepperd's
    method: each row is computed from its largest component, so 180-degree turns work)."""
    r = np.asarray(rot, dtype=np.float64).reshape(-1, 3, 3)
    tr = np.trace(r, axis1=1, axis2=2)
    diag = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    pick = np.argmax(diag, axis=1)
    d21, d12 = r[:, 2, 1], r[:, 1, 2]
    d02, d20 = r[:, 0, 2], r[:, 2, 0]
    d10, d01 = r[:, 1, 0], r[:, 0, 1]
    cands = np.stack(
        [
            np.stack([1.0 + tr, d21 - d12, d02 - d20, d10 - d01], axis=1),
            np.stack([d21 - d12, 1.0 + 2 * r[:, 0, 0] - tr, d01 + d10, d02 + d20], axis=1),
            np.stack([d02 - d20, d01 + d10, 1.0 + 2 * r[:, 1, 1] - tr, d12 + d21], axis=1),
            np.stack([d10 - d01, d02 + d20, d12 + d21, 1.0 + 2 * r[:, 2, 2] - tr], axis=1),
        ],
        axis=1,
    )  # (n, 4 candidates, 4)
    q = cands[np.arange(r.shape[0]), pick]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q * np.where(q[:, :1] < 0.0, -1.0, 1.0)


def ellipsoid_poses(
    cov: np.ndarray, *, sigmas: float = 2.0, min_radius: float = 2e-4
) -> tuple[np.ndarray, np.ndarray]:
    """Orientation and semi-axes of the ``sigmas``-sigma ellipsoids of covariances.

    Args:
        cov: (n, 3, 3) position covariances [m^2] (symmetric; tiny negative
            eigenvalues from round-off are treated as 0).
        sigmas: how many standard deviations the semi-axes span.
        min_radius: smallest semi-axis drawn [m] (a degenerate direction stays visible).

    Returns:
        wxyz (n, 4) rotating the unit sphere's axes onto the eigenvectors, and
        scales (n, 3) the semi-axes along them [m].
    """
    c = np.asarray(cov, dtype=np.float64).reshape(-1, 3, 3)
    c = 0.5 * (c + np.swapaxes(c, 1, 2))
    vals, vecs = np.linalg.eigh(c)
    flip = np.linalg.det(vecs) < 0.0
    vecs[flip, :, 2] *= -1.0  # a proper rotation (det +1)
    scales = np.maximum(sigmas * np.sqrt(np.maximum(vals, 0.0)), min_radius)
    return matrix_to_wxyz(vecs), scales


def polyline_segments(
    paths: list[np.ndarray], *, colors: np.ndarray | None = None, at_most: int = 200
) -> tuple[np.ndarray, np.ndarray]:
    """Line segments of several polylines, one colour each.

    Args:
        paths: polylines, each (n_i, 3) [m]; each is decimated to ``at_most`` points.
        colors: (len(paths), 3) uint8, default :data:`DEMO_PALETTE` cycled.
        at_most: largest number of points kept per polyline.

    Returns:
        points (N, 2, 3) float32 segment ends [m] and colours (N, 2, 3) uint8.
    """
    pal = DEMO_PALETTE if colors is None else np.asarray(colors, dtype=np.uint8)
    pts: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    for i, path in enumerate(paths):
        p = np.asarray(path, dtype=np.float64).reshape(-1, 3)
        p = p[decimate(p.shape[0], at_most)]
        if p.shape[0] < 2:
            continue
        seg = np.stack([p[:-1], p[1:]], axis=1)
        pts.append(seg)
        cols.append(np.broadcast_to(pal[i % len(pal)], seg.shape).astype(np.uint8))
    if not pts:
        return np.zeros((0, 2, 3), np.float32), np.zeros((0, 2, 3), np.uint8)
    return np.concatenate(pts).astype(np.float32), np.concatenate(cols)


def arrow_points(
    origins: np.ndarray,
    vectors: np.ndarray,
    *,
    m_per_unit: float,
    max_length: float,
) -> np.ndarray:
    """Arrows (n, 2, 3) [m] from ``origins`` (n, 3) [m] along ``vectors`` (n, 3) (e.g.
    forces [N]), ``m_per_unit`` metres per unit of magnitude, capped at ``max_length`` [m]
    (direction kept)."""
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    v = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    mag = np.linalg.norm(v, axis=1, keepdims=True)
    length = np.minimum(mag * m_per_unit, max_length)
    direction = np.divide(v, mag, out=np.zeros_like(v), where=mag > 0.0)
    return np.stack([o, o + direction * length], axis=1)
