"""``lfd-studio bench learn``: DTW / SMMD-DTW / GMR throughput against peers.

Prints one JSON object (``--json`` or not: this bench has no human format).
All inputs are synthetic 10-phase, 6-channel demonstrations seen through
random monotone time warps plus noise (seeded). Timings are medians of a few
repetitions after a warm-up call (JIT, caches); ``*_reps`` keys say how many.

Keys:
    dtw_mcells_s, dtaidistance_mcells_s, tslearn_mcells_s: one warping
        path, N = 8000 x 8000 cells, 6 channels, squared-Euclidean cost
        (ours; ``dtaidistance.dtw_ndim.warping_path(use_c=True)``;
        ``tslearn.metrics.dtw_path``), single thread, path included.
    dtw_distance_mcells_s: ours, distance only.
    smmd_6x16k_s: SMMD-DTW of 6 demos x 16,000 samples: normalisation,
        K-means (10 phases), medoid search (15 pairs) and 5 stitched paths,
        thread pool over pairs.
    whole_6x16k_s: the same with whole-sequence DTW (medoid included).
    whole_ref0_6x16k_s, whole_ref0_6x16k_dtaidistance_s: 5 whole-sequence
        paths to demo 0 (ours in the thread pool; dtaidistance's C code holds
        the GIL, so it runs them one after another), and their ratio.
    gmr_predict_speedup_vs_gmr: means and 3x3 covariances at 10,000 query
        times, ours vs ``gmr.GMM.condition([0], t).to_mvn()`` per query
        (the gmr loop is timed on ``gmr_condition_queries_timed`` queries and
        scaled to 10,000 when ``gmr_condition_scaled`` is true).
    gmr_means_speedup_vs_gmr_predict: means only, ours vs ``gmr.GMM.predict``.
    align_6x30k_peak_mb: peak memory increase of SMMD-aligning 6 x 30,000
        samples in a fresh subprocess (data made and kernels warmed first):
        VmHWM after minus VmRSS before, with the high-water mark reset through
        /proc/self/clear_refs (else the ru_maxrss delta; the method key says
        which); plus the tracemalloc peak of the same call (numpy-side
        allocations only: numba's O(m) row buffers are not traced).
    tp_learn_6x1k_s: ``learn`` with frames (start, jack) from 6 synthetic
        insertions of ~1,000 samples taught at 3 jack poses (median of 3).
    tp_predict_1k_2frames_ms: TP-GMR at 1,000 query times at a new situation
        (2 frames): product of Gaussians plus GMR (median of 50);
        tp_product_ms: the product alone; plain_predict_1k_ms: plain GMR of
        the same mixture at the same times.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

N_DTW = 8000
N_ALIGN = 16_000
N_MEM = 30_000
N_QUERY = 10_000
N_GMR_LOOP = 1000


def synth(count: int, samples: int, seed: int = 0) -> list[np.ndarray]:
    """``count`` (samples, 6) multi-phase signals, each through its own time warp."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(11, 6))
    out = []
    for _ in range(count):
        knots = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 10))])
        u = np.interp(np.linspace(0, 10, samples), knots / knots[-1] * 10, np.arange(11.0))
        k = np.minimum(u.astype(int), 9)
        s = (u - k)[:, None]
        smooth = 10 * s**3 - 15 * s**4 + 6 * s**5
        sig = centres[k] + smooth * (centres[k + 1] - centres[k])
        sig = sig + 0.2 * np.sin(2 * np.pi * u[:, None] * np.arange(1, 7))
        out.append(sig + rng.normal(0, 0.02, sig.shape))
    return out


def _median(fn: Callable[[], Any], reps: int, warm: bool = True) -> float:
    if warm:
        fn()
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _bench_dtw(out: dict[str, Any]) -> None:
    from dtaidistance import dtw_ndim
    from tslearn.metrics import dtw_path as ts_dtw_path

    from learning import dtw_distance, dtw_path

    a, b = synth(2, N_DTW, seed=1)
    cells = N_DTW * N_DTW / 1e6
    dtw_path(a[:50], b[:50])
    out["dtw_mcells_s"] = round(cells / _median(lambda: dtw_path(a, b), 5), 1)
    out["dtw_distance_mcells_s"] = round(cells / _median(lambda: dtw_distance(a, b), 5), 1)
    t = _median(lambda: dtw_ndim.warping_path(a, b, use_c=True), 3)
    out["dtaidistance_mcells_s"] = round(cells / t, 1)
    ts_dtw_path(a[:50], b[:50])  # numba JIT of tslearn (not cached)
    out["tslearn_mcells_s"] = round(cells / _median(lambda: ts_dtw_path(a, b), 3), 1)
    ours = dtw_path(a, b)
    _, theirs = dtw_ndim.warping_path(a, b, use_c=True, include_distance=True)
    out["dtw_distance_rel_diff_vs_dtaidistance"] = abs(ours.distance - theirs) / theirs
    out["dtw_reps"] = {"ours": 5, "dtaidistance": 3, "tslearn": 3}


def _smmd(signals: list[np.ndarray], whole: bool = False) -> Any:
    from learning import ChannelScaler, align, segment_phases

    scaler = ChannelScaler.fit(signals)
    z = [scaler.transform(s) for s in signals]
    if whole:
        return align(z, None)
    t = [np.linspace(0.0, 1.0, len(s)) for s in signals]
    return align(z, segment_phases(t, z, phases=10).bounds)


def _bench_align(out: dict[str, Any]) -> None:
    from dtaidistance import dtw_ndim

    from learning import align

    demos = synth(6, N_ALIGN, seed=2)
    _smmd([d[:2000] for d in demos])
    out["smmd_6x16k_s"] = round(_median(lambda: _smmd(demos), 3), 3)
    out["smmd_6x16k_cells"] = _smmd(demos).cells
    t0 = time.perf_counter()
    out["whole_6x16k_cells"] = _smmd(demos, whole=True).cells
    out["whole_6x16k_s"] = round(time.perf_counter() - t0, 3)
    out["whole_vs_smmd_ratio"] = round(out["whole_6x16k_s"] / out["smmd_6x16k_s"], 2)
    t0 = time.perf_counter()
    align(demos, None, reference=0)
    ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    for d in demos[1:]:
        dtw_ndim.warping_path(demos[0], d, use_c=True)
    theirs = time.perf_counter() - t0
    out["whole_ref0_6x16k_s"] = round(ours, 3)
    out["whole_ref0_6x16k_dtaidistance_s"] = round(theirs, 3)
    out["whole_ref0_speedup_vs_dtaidistance"] = round(theirs / ours, 2)
    out["align_threads"] = os.cpu_count()


def _bench_gmr(out: dict[str, Any]) -> None:
    import gmr

    from learning import condition, fit_gmm

    rng = np.random.default_rng(3)
    sig = synth(6, 10_000, seed=3)
    t = np.linspace(0.0, 10.0, 10_000)
    X = np.vstack([np.column_stack([t, s]) for s in sig])[::2]  # 30k samples
    t0 = time.perf_counter()
    g = fit_gmm(X, components=12)
    out["gmm_fit_s"] = round(time.perf_counter() - t0, 3)
    out["gmm_fit_samples"] = int(X.shape[0])
    tq = rng.uniform(0.0, 10.0, N_QUERY)
    ours = _median(lambda: condition(g, tq), 5)
    ours_mean = _median(lambda: condition(g, tq, covariance=False), 5)
    ref = gmr.GMM(n_components=12, priors=g.weights, means=g.means, covariances=g.covariances)
    t0 = time.perf_counter()
    for x in tq[:N_GMR_LOOP]:
        ref.condition([0], [x]).to_mvn()
    loop = (time.perf_counter() - t0) * N_QUERY / N_GMR_LOOP
    theirs_mean = _median(lambda: ref.predict([0], tq[:, None]), 3)
    out["gmr_predict_10k_s"] = round(ours, 4)
    out["gmr_library_condition_10k_s"] = round(loop, 3)
    out["gmr_condition_queries_timed"] = N_GMR_LOOP
    out["gmr_condition_scaled"] = N_GMR_LOOP != N_QUERY
    out["gmr_predict_speedup_vs_gmr"] = round(loop / ours, 1)
    out["gmr_means_10k_s"] = round(ours_mean, 4)
    out["gmr_library_predict_10k_s"] = round(theirs_mean, 4)
    out["gmr_means_speedup_vs_gmr_predict"] = round(theirs_mean / ours_mean, 2)


def _tp_demos(count: int, samples: int, seed: int) -> tuple[list[Any], list[dict[str, Any]]]:
    """``count`` insertions of ~``samples`` samples: start -> above the jack -> mouth ->
    full depth, the waypoints after the start fixed in the jack's frame (3 jack poses)."""
    from learning import Frame, Trajectory

    rng = np.random.default_rng(seed)
    local = np.array([[-0.06, 0, 0.08], [0, 0, 0.04], [0, 0, 0], [0, 0, -0.015], [0, 0, -0.015]])
    poses = ((0.55, -0.08, -0.45), (0.48, 0.04, 0.05), (0.60, 0.10, 0.5))
    demos, frames = [], []
    for k in range(count):
        jack = Frame.planar(*poses[k % 3], z=0.1)
        sx, sy = np.array([0.35, 0.0]) + rng.normal(0, 0.02, 2)
        start = Frame.planar(float(sx), float(sy), 0.0, z=0.3)
        knots = np.concatenate([[0.0], np.cumsum(rng.uniform(0.7, 1.3, 5))])
        u = np.interp(np.linspace(0, knots[-1], samples), knots, np.arange(6.0))
        seg = np.minimum(u.astype(int), 4)
        s = (u - seg)[:, None]
        way = np.vstack([start.origin, jack.to_base(local)])
        pos = way[seg] + (10 * s**3 - 15 * s**4 + 6 * s**5) * (way[seg + 1] - way[seg])
        f_local = np.zeros((samples, 3))
        f_local[:, 2] = np.where(seg == 3, -8.0 * np.sin(np.pi * s[:, 0]), 0.0)
        force = jack.rotate_to_base(f_local) + rng.normal(0, 0.1, (samples, 3))
        t = np.linspace(0.0, 6.0 * rng.uniform(0.9, 1.1), samples)
        demos.append(Trajectory(t=t, position=pos + rng.normal(0, 1e-4, pos.shape), force=force))
        frames.append({"start": start, "jack": jack})
    return demos, frames


def _bench_tp(out: dict[str, Any]) -> None:
    from learning import Frame, learn
    from learning.model import predict_gmm

    demos, frames = _tp_demos(6, 1000, seed=5)
    learn(demos[:3], frames=frames[:3])  # warm: imports, caches
    out["tp_learn_6x1k_s"] = round(_median(lambda: learn(demos, frames=frames), 3, False), 3)
    model = learn(demos, frames=frames)
    task = model.task
    assert task is not None
    new = {
        "start": Frame.planar(0.36, 0.01, 0.0, z=0.3),
        "jack": Frame.planar(0.56, 0.0, 0.2, z=0.1),
    }
    tq = np.linspace(0.0, model.duration, 1000)
    ordered = [new["start"], new["jack"]]
    out["tp_predict_1k_2frames_ms"] = round(1e3 * _median(lambda: model.predict(tq, new), 50), 3)
    out["tp_product_ms"] = round(1e3 * _median(lambda: task.gmm.in_base(ordered), 50), 3)
    out["plain_predict_1k_ms"] = round(1e3 * _median(lambda: predict_gmm(model.gmm, tq), 50), 3)
    out["tp_components"] = task.gmm.components


def _status_kb(key: str) -> float | None:
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return float(line.split()[1])
    except OSError:
        pass
    return None


def _reset_peak() -> bool:
    """Reset VmHWM to the current RSS (Linux >= 4.0), so JIT/import peaks do not mask ours."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _memory_child() -> None:
    """Run in a subprocess: peak memory increase [MiB] of one 6 x 30k SMMD alignment."""
    import tracemalloc

    demos = synth(6, N_MEM, seed=4)
    _smmd([d[:3000] for d in demos])  # warm: numba caches, sklearn, thread pool
    reset = _reset_peak()
    rss0 = _status_kb("VmRSS") if reset else None
    maxrss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    _smmd(demos)
    wall = time.perf_counter() - t0
    hwm = _status_kb("VmHWM")
    if reset and rss0 is not None and hwm is not None:
        delta, method = (hwm - rss0) / 1024, "VmHWM - VmRSS after clear_refs, fresh subprocess"
    else:
        delta = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - maxrss0) / 1024
        method = "ru_maxrss delta of a fresh subprocess"
    tracemalloc.start()
    _smmd(demos)
    traced = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(json.dumps({"delta_mb": delta, "method": method, "traced_mb": traced, "wall_s": wall}))


def _bench_memory(out: dict[str, Any]) -> None:
    code = "from app.commands.bench_learn import _memory_child; _memory_child()"
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    child = json.loads(res.stdout.strip().splitlines()[-1])
    out["align_6x30k_peak_mb"] = round(child["delta_mb"], 1)
    out["align_6x30k_peak_method"] = child["method"]
    out["align_6x30k_tracemalloc_peak_mb"] = round(child["traced_mb"], 1)
    out["align_6x30k_s"] = round(child["wall_s"], 3)


def main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    out: dict[str, Any] = {"cpu_count": os.cpu_count()}
    for part in (_bench_dtw, _bench_align, _bench_gmr, _bench_tp, _bench_memory):
        part(out)
    out["bench_wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(out))
    return 0
