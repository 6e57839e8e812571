"""Task-parameterised GMM/GMR: reduction to plain GMR, the product of Gaussians,
equivariance under rigid motions, generalisation to a new jack pose, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from learning import (
    Frame,
    GaussianMixture,
    InvalidFrame,
    LearnConfig,
    LearnedModel,
    TaskGMM,
    gaussian_product,
    learn,
)
from learning.frames import quat_from_matrix, quat_mul
from learning.model import predict_gmm
from tests.learning.synthetic import insertion_demos
from tests.learning.synthetic_tp import BOTTOM, TPDemo, grasp_at, tp_demos

Taught = tuple[list[TPDemo], LearnedModel]


@pytest.fixture(scope="module")
def taught() -> Taught:
    demos = tp_demos(6, seed=4)  # 2 demos at each of 3 jack poses
    return demos, learn(demos, frames=[d.frames for d in demos])


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _random_spd(rng: np.random.Generator, k: int, d: int) -> np.ndarray:
    m = rng.normal(size=(k, d, d))
    return m @ m.transpose(0, 2, 1) + 0.3 * np.eye(d)


def _close(a: np.ndarray, b: np.ndarray, rel: float) -> None:
    """Equal to ``rel`` relative to the larger array's magnitude."""
    np.testing.assert_allclose(a, b, rtol=rel, atol=rel * float(np.abs(b).max()))


def test_single_identity_frame_is_todays_gmr() -> None:
    demos = insertion_demos(4, seed=5)
    plain = learn(demos, config=LearnConfig(clusters=6, components=8))
    tp = learn(
        demos, config=LearnConfig(clusters=6, components=8), frames=[{"jack": Frame.identity()}] * 4
    )
    assert tp.frame_names == ("jack",) and plain.frame_names == ()
    t = np.linspace(-0.5, plain.duration + 0.5, 501)
    for a, b in zip(tp.predict(t, {"jack": Frame.identity()}), plain.predict(t), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=0)
    np.testing.assert_allclose(tp.position, plain.position, rtol=1e-9, atol=0)
    np.testing.assert_allclose(tp.force_cov, plain.force_cov, rtol=1e-9, atol=0)
    # retrieval alone: a 1-frame TP-GMM at the identity is the mixture itself
    rng = np.random.default_rng(0)
    w = rng.uniform(0.2, 1.0, 5)
    g = GaussianMixture(
        weights=w / w.sum(), means=rng.normal(size=(5, 7)), covariances=_random_spd(rng, 5, 7)
    )
    one = TaskGMM(weights=g.weights, means=g.means[None], covariances=g.covariances[None])
    for a, b in zip(
        predict_gmm(one.in_base([Frame.identity()]), t), predict_gmm(g, t), strict=True
    ):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=0)


def test_product_of_two_gaussians_by_hand() -> None:
    # N([0, 0], diag(1, 4)) * N([3, 1], diag(4, 1)): per axis 1/v = 1/v1 + 1/v2,
    # m = v (m1/v1 + m2/v2) -> v = 0.8 on both axes, m = (0.6, 0.8)
    means = np.array([[[0.0, 0.0]], [[3.0, 1.0]]])
    covs = np.array([[np.diag([1.0, 4.0])], [np.diag([4.0, 1.0])]])
    mean, cov = gaussian_product(means, covs)
    np.testing.assert_allclose(mean, [[0.6, 0.8]], rtol=1e-12)
    np.testing.assert_allclose(cov, [np.diag([0.8, 0.8])], rtol=1e-12, atol=1e-15)
    # correlated, 3 factors: the log of the product minus the log of the result
    # is the same constant at every point x
    rng = np.random.default_rng(1)
    mu, sig = rng.normal(size=(3, 1, 4)), _random_spd(rng, 3, 4)[:, None]
    m, c = gaussian_product(mu, sig)

    def logn(x: np.ndarray, m: np.ndarray, c: np.ndarray) -> np.ndarray:
        d = x - m
        return -0.5 * (np.einsum("ni,ij,nj->n", d, np.linalg.inv(c), d) + np.linalg.slogdet(c)[1])

    x = rng.normal(size=(20, 4)) * 3
    gap = sum(logn(x, mu[j, 0], sig[j, 0]) for j in range(3)) - logn(x, m[0], c[0])
    np.testing.assert_allclose(gap, gap[0], rtol=0, atol=1e-9)


def test_frames_map_and_multiply_like_the_direct_formula() -> None:
    """One component, frame B turned 90° about z at (1, 0, 0): B's x variance
    becomes the base y variance, its force too; time is never transformed."""
    local = np.diag([1.0, 1.0, 4.0, 9.0, 0.25, 1.0, 4.0])  # t, x, y, z, Fx, Fy, Fz
    mu_b = np.array([0.5, 0.2, 0.0, 0.1, 2.0, 0.0, -1.0])
    g = TaskGMM(
        weights=np.ones(1),
        means=np.stack([np.zeros((1, 7)), mu_b[None]]),
        covariances=np.stack([local[None], local[None]]),
    )
    b = Frame.planar(1.0, 0.0, np.pi / 2)
    out = g.in_base([Frame.identity(), b])
    # B in the base frame: mean t 0.5, position (1, 0.2, 0.1), force (0, 2, -1);
    # variances: x 4 (was y), y 1 (was x), z 9, Fx 1, Fy 0.25, Fz 4
    v_b = np.array([1.0, 4.0, 1.0, 9.0, 1.0, 0.25, 4.0])
    m_b = np.array([0.5, 1.0, 0.2, 0.1, 0.0, 2.0, -1.0])
    v_a = np.diag(local)
    v = 1.0 / (1.0 / v_a + 1.0 / v_b)
    np.testing.assert_allclose(out.covariances[0], np.diag(v), atol=1e-12)
    np.testing.assert_allclose(out.means[0], v * m_b / v_b, atol=1e-12)
    # random full covariances and frames against the plain formula
    rng = np.random.default_rng(2)
    P, K = 3, 4
    g = TaskGMM(
        weights=np.full(K, 1 / K),
        means=rng.normal(size=(P, K, 7)),
        covariances=np.stack([_random_spd(rng, K, 7) for _ in range(P)]),
    )
    frames = [Frame(rotation=_random_rotation(rng), origin=rng.normal(size=3)) for _ in range(P)]
    out = g.in_base(frames)
    for k in range(K):
        lam, eta = np.zeros((7, 7)), np.zeros(7)
        for j, f in enumerate(frames):
            A = np.eye(7)
            A[1:4, 1:4] = A[4:7, 4:7] = f.rotation
            bj = np.r_[0.0, f.origin, 0.0, 0.0, 0.0]
            inv = np.linalg.inv(A @ g.covariances[j, k] @ A.T)
            lam += inv
            eta += inv @ (A @ g.means[j, k] + bj)
        np.testing.assert_allclose(out.covariances[k], np.linalg.inv(lam), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out.means[k], np.linalg.solve(lam, eta), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rigid_motion_of_all_frames_moves_the_prediction(taught: Taught, seed: int) -> None:
    demos, model = taught
    rng = np.random.default_rng(seed)
    motion = Frame(rotation=_random_rotation(rng), origin=rng.normal(0, 0.3, 3))
    here = demos[seed].frames
    there = {n: motion.compose(f) for n, f in here.items()}
    t = np.linspace(0.0, model.duration, 1000)
    a, b = model.predict(t, here), model.predict(t, there)
    R, o = motion.rotation, motion.origin
    _close(b.position, a.position @ R.T + o, 1e-9)
    _close(b.force, a.force @ R.T, 1e-9)
    _close(b.position_cov, R @ a.position_cov @ R.T, 1e-8)
    _close(b.force_cov, R @ a.force_cov @ R.T, 1e-8)
    qa, qb = model.at(here).orientation, model.at(there).orientation
    assert qa is not None and qb is not None
    expect = quat_mul(motion.quaternion, qa)
    np.testing.assert_allclose(np.abs(np.sum(qb * expect, axis=1)), 1.0, atol=1e-9)


def test_generalises_to_a_new_jack_pose(taught: Taught) -> None:
    _, model = taught
    jack = Frame.planar(0.57, 0.01, 0.2, z=0.10)  # inside the taught range, not taught
    new = {"start": Frame.planar(0.36, 0.02, 0.0, z=0.29), "jack": jack}
    goal = jack.to_base(BOTTOM[None])[0]
    moved = model.at(new)
    assert np.linalg.norm(moved.position[-1] - goal) < 1e-3, "ends at full depth in the new jack"
    plain = learn(taught[0])
    assert np.linalg.norm(plain.position[-1] - goal) > 5e-3, "a plain model cannot"
    assert moved.orientation is not None
    np.testing.assert_allclose(np.abs(moved.orientation @ grasp_at(jack)), 1.0, atol=1e-6)
    np.testing.assert_array_equal(model.orientation_at(new), moved.orientation)
    push = moved.force[np.argmin(moved.force[:, 2])]  # the insertion peak
    heading = np.arctan2(push[1], push[0])  # the friction along the jack's x axis
    assert abs(heading - jack.yaw) < np.radians(5) and push[2] < -5.0
    np.testing.assert_allclose(model.predict(moved.t, new).position, moved.position, rtol=1e-12)


def test_stored_reference_is_the_reference_demos_situation(taught: Taught) -> None:
    demos, model = taught
    assert model.frame_names == ("start", "jack") and model.task is not None
    assert model.task.align == "jack"
    taught_frames = model.taught_frames
    assert len(taught_frames) == 6
    for d, f in zip(demos, taught_frames, strict=True):
        for n in ("start", "jack"):
            np.testing.assert_array_equal(f[n].origin, d.frames[n].origin)
            np.testing.assert_array_equal(f[n].rotation, d.frames[n].rotation)
    pred = model.predict(model.t)
    np.testing.assert_array_equal(pred.position, model.position)
    again = model.at(taught_frames[model.reference])
    np.testing.assert_allclose(again.position, model.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(again.force, model.force, rtol=0, atol=1e-9)
    assert len(model.quality["rms_position_error_m"]) == 6


def test_quaternions_and_planar_frames() -> None:
    f = Frame.planar(0.1, -0.2, 2.5, z=0.3)
    assert f.yaw == pytest.approx(2.5) and np.allclose(f.origin, [0.1, -0.2, 0.3])
    np.testing.assert_allclose(f.quaternion, [np.cos(1.25), 0, 0, np.sin(1.25)], atol=1e-15)
    rng = np.random.default_rng(3)
    for _ in range(20):
        R = _random_rotation(rng)
        w, x, y, z = quat_from_matrix(R[None])[0]
        back = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ])  # fmt: skip
        np.testing.assert_allclose(back, R, atol=1e-12)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(f.to_local(f.to_base(p)), p, atol=1e-15)


def test_bad_frames_are_refused(taught: Taught) -> None:
    demos, model = taught
    with pytest.raises(InvalidFrame, match="proper rotation"):
        Frame(rotation=np.diag([1.0, 1.0, -1.0]), origin=np.zeros(3))  # a reflection
    with pytest.raises(InvalidFrame, match="proper rotation"):
        Frame(rotation=np.eye(3) * 1.01, origin=np.zeros(3))
    with pytest.raises(InvalidFrame, match="shape"):
        Frame(rotation=np.eye(2), origin=np.zeros(3))
    with pytest.raises(InvalidFrame, match="NaN"):
        Frame(rotation=np.eye(3), origin=np.array([0.0, np.nan, 0.0]))
    with pytest.raises(InvalidFrame, match="finite"):
        Frame.planar(0.0, 0.0, float("inf"))
    frames = [d.frames for d in demos]
    with pytest.raises(InvalidFrame, match="one per demonstration"):
        learn(demos, frames=frames[:-1])
    with pytest.raises(InvalidFrame, match=r"frames\[2\]"):
        learn(demos, frames=[*frames[:2], {"jack": frames[2]["jack"]}, *frames[3:]])
    with pytest.raises(InvalidFrame, match="must be a learning.Frame"):
        bad: dict[str, object] = {"start": (0, 0, 0), "jack": frames[0]["jack"]}
        learn(demos, frames=[*frames[:-1], bad])  # pyright: ignore[reportArgumentType]
    with pytest.raises(InvalidFrame, match="not one of the frames"):
        learn(demos, frames=frames, align_frame="table")
    with pytest.raises(InvalidFrame, match="needs frames"):
        learn(demos, align_frame="jack")
    with pytest.raises(
        InvalidFrame, match=r"has frames \['jack'\]; the model's frames are \['start', 'jack'\]"
    ):
        model.predict([0.0, 1.0], {"jack": frames[0]["jack"]})
    plain = learn(insertion_demos(2, seed=1), config=LearnConfig(clusters=4, components=4))
    with pytest.raises(InvalidFrame, match="learned without frames"):
        plain.predict([0.0], frames[0])
    with pytest.raises(InvalidFrame, match="learned without frames"):
        plain.at(frames[0])
    with pytest.raises(InvalidFrame, match="give exactly these names"):
        model.orientation_at({**frames[0], "table": Frame.identity()})
    assert plain.predict([0.0], {}).position.shape == (1, 3)
