#!/usr/bin/env python3
"""Time Python peers of vesta's `KalmanBank` (many independent Kalman filters stepped together).

Usage (one thread, as the shared kit runs its peers):
  env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
      ~/.cache/vesta-peers/venv/bin/python benches/peers/bank_peers.py [tag]
It needs the shared kit's venv (bash ../shared/peers/setup.sh) plus simdkalman
(bash benches/peers/setup.sh). Results go to $PEERS_WORK/results/bank_peers_<tag>.json
(PEERS_WORK defaults to ~/.cache/vesta-peers; tag defaults to run1).

The scenario is the one of benches/bank.rs:
- Model: vesta's `LinearSystem::constant_velocity(&ConstantVelocity::default())`, a 2-D
  constant-velocity target, state [px, py, vx, vy], dt = 0.1, acceleration PSD q = 0.5,
  position measurements with variance r = 0.25:
    A  = [[1,0,dt,0],[0,1,0,dt],[0,0,1,0],[0,0,0,1]],   C = [[1,0,0,0],[0,1,0,0]],
    Σw = q [[dt³/3,0,dt²/2,0],[0,dt³/3,0,dt²/2],[dt²/2,0,dt,0],[0,dt²/2,0,dt]],   Σv = r I₂.
- Prior of every filter: mean 0, covariance I₄.
- One filter-step = one update with that step's measurement y_t, then one prediction, so
  the state a filter holds before step t is x_{t|t-1} (the prior is x_{0|-1}).
- Measurements: each filter has a constant velocity v ~ N(0, 1) per axis; at step t the
  measured position is v·(t·dt) + N(0, 0.5²) per axis. Drawn with numpy's Generator,
  seed 20261218: the same distribution as benches/bank.rs, not the same numbers (that
  one uses Rust's StdRng). The filters' cost does not depend on the values.
- Shapes: A = 10,000 filters x 1,000 steps, B = 100 filters x 100,000 steps.

The peers:
- "numpy batch (Joseph)": written here. Means (B,4) and covariances (B,4,4), matmul over
  the batch, a Python loop over the steps. The update is in the Joseph form, as vesta's:
  P⁺ = (I − K C) P (I − K C)ᵀ + K Σv Kᵀ, with K from np.linalg.solve(S, ·).
- "simdkalman compute(filtered)": simdkalman's offline call over all steps at once, data
  of shape (filters, steps, 2). It uses the standard form P⁺ = P − K C P with an explicit
  inv(S), checks each update for NaN measurements, and stores the filtered mean and
  covariance of every step (it allocates the covariances even when not asked for them).
- "simdkalman update+predict_next loop": simdkalman's per-step methods called in a Python
  loop, keeping only the current state (what a tracker would do; like `bank_step`).

Timing: each peer and scenario first runs a short pilot (the first 1 % of the steps,
which is also the warm-up) to estimate a full run. If a full run would take more than
60 s, only a prefix of the steps is timed (at most 10 % of them, sized to about 20 s);
the cost per filter-step does not change along the run, so ns per filter-step is the
timed time / (filters x timed steps). Up to 3 timed runs, fewer when each takes more than
20 s (the median is printed). Before timing, all peers are checked against each other
and against filterpy (Joseph form, one filter at a time) on 5 filters x 50 steps.
"""
import json
import os
import platform
import sys
import time

import numpy as np
import filterpy
from filterpy.kalman import KalmanFilter as FilterpyKalman
import simdkalman
from importlib.metadata import version as package_version
from threadpoolctl import threadpool_info, threadpool_limits

ROOT = os.environ.get("PEERS_WORK", os.path.join(os.path.expanduser("~"), ".cache", "vesta-peers"))
RES = os.path.join(ROOT, "results")
TAG = sys.argv[1] if len(sys.argv) > 1 else "run1"

SEED = 20261218
SCENARIOS = [("A: 10k filters x 1000", 10_000, 1_000), ("B: 100 filters x 100k", 100, 100_000)]
FULL_RUN_LIMIT_S = 60.0  # above this estimate, time a prefix of the steps instead
PREFIX_TARGET_S = 20.0   # how long a timed prefix should take
MAX_REPEAT = 3

# ---- the model (vesta's ConstantVelocity::default())
DT, Q_PSD, R_VAR = 0.1, 0.5, 0.25
A = np.array([[1, 0, DT, 0], [0, 1, 0, DT], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)
C = np.array([[1, 0, 0, 0], [0, 1, 0, 0]], dtype=float)
d3, d2 = DT ** 3 / 3, DT ** 2 / 2
SW = Q_PSD * np.array([[d3, 0, d2, 0], [0, d3, 0, d2], [d2, 0, DT, 0], [0, d2, 0, DT]])
SV = R_VAR * np.eye(2)
X0, P0 = np.zeros(4), np.eye(4)


def measurements(filters, steps, seed=SEED):
    """Step-major measurements, shape (steps, filters, 2): ys[t, i] is filter i's y_t."""
    rng = np.random.default_rng(seed)
    v = rng.standard_normal((filters, 2))                 # each target's velocity
    ys = rng.normal(0.0, 0.5, size=(steps, filters, 2))   # measurement noise, σ = 0.5
    ys += (np.arange(steps) * DT)[:, None, None] * v[None, :, :]
    return ys


# ---- peer 1: a vectorised numpy bank, Joseph form
def numpy_bank(ys, record=False):
    """Runs every filter over ys (steps, B, 2). Returns the final state (x, P), that is
    x_{T|T-1} and its covariance, and with record=True also the filtered means x_{t|t},
    shape (steps, B, 4)."""
    steps, b, _ = ys.shape
    x = np.tile(X0, (b, 1))          # (B, 4)
    P = np.tile(P0, (b, 1, 1))       # (B, 4, 4)
    I4, At, Ct = np.eye(4), A.T, C.T
    filtered = np.empty((steps, b, 4)) if record else None
    for t in range(steps):
        # update with y_t
        PCt = P @ Ct                                         # (B, 4, 2)
        S = C @ PCt + SV                                     # (B, 2, 2), innovation covariance
        K = np.linalg.solve(S, PCt.transpose(0, 2, 1)).transpose(0, 2, 1)  # P Cᵀ S⁻¹ (S symmetric)
        x = x + (K @ (ys[t] - x @ Ct)[:, :, None])[:, :, 0]
        IKC = I4 - K @ C                                     # (B, 4, 4)
        P = IKC @ P @ IKC.transpose(0, 2, 1) + K @ SV @ K.transpose(0, 2, 1)  # Joseph form
        if record:
            filtered[t] = x
        # predict
        x = x @ At
        P = A @ P @ At + SW
    return x, P, filtered


# ---- peers 2 and 3: simdkalman
KF = simdkalman.KalmanFilter(state_transition=A, process_noise=SW, observation_model=C, observation_noise=SV)


def simdkalman_compute(data):
    """simdkalman's offline forward filter over data (filters, steps, 2).
    Returns the filtered means x_{t|t}, shape (filters, steps, 4)."""
    r = KF.compute(data, 0, initial_value=X0, initial_covariance=P0, filtered=True, smoothed=False,
                   states=True, covariances=False, observations=False)
    return r.filtered.states.mean


def simdkalman_loop(ys):
    """simdkalman's per-step update and predict_next over ys (steps, filters, 2), keeping
    only the current state. Returns the final (x, P), x_{T|T-1}."""
    steps, b, _ = ys.shape
    m = np.tile(X0[:, None], (b, 1, 1))   # (B, 4, 1): simdkalman keeps means as columns
    P = np.tile(P0, (b, 1, 1))
    for t in range(steps):
        m, P, _ = KF.update(m, P, ys[t][:, :, None])
        m, P = KF.predict_next(m, P)
    return m[:, :, 0], P


# ---- the reference check on a small case
def filterpy_filtered(ys):
    """filterpy, one filter at a time (its update is the Joseph form). Filtered means (steps, B, 4)."""
    steps, b, _ = ys.shape
    out = np.empty((steps, b, 4))
    for i in range(b):
        kf = FilterpyKalman(dim_x=4, dim_z=2)
        kf.F, kf.H, kf.Q, kf.R = A.copy(), C.copy(), SW.copy(), SV.copy()
        kf.x, kf.P = X0.copy(), P0.copy()
        for t in range(steps):
            kf.update(ys[t, i])
            out[t, i] = kf.x
            kf.predict()
    return out


def agreement_check():
    ys = measurements(5, 50, seed=SEED + 1)
    x_np, _, filt_np = numpy_bank(ys, record=True)
    filt_simd = simdkalman_compute(np.ascontiguousarray(ys.transpose(1, 0, 2))).transpose(1, 0, 2)
    x_loop, _ = simdkalman_loop(ys)
    filt_fp = filterpy_filtered(ys)
    diffs = {
        "simdkalman compute vs numpy, filtered means": float(np.abs(filt_simd - filt_np).max()),
        "simdkalman loop vs numpy, final x_{T|T-1}": float(np.abs(x_loop - x_np).max()),
        "filterpy vs numpy, filtered means": float(np.abs(filt_fp - filt_np).max()),
    }
    print("agreement on 5 filters x 50 steps (max |difference|, must be <= 1e-9):")
    ok = True
    for what, d in diffs.items():
        good = d <= 1e-9
        ok &= good
        print(f"  {what:44s} {d:.2e}  {'ok' if good else 'FAIL'}")
    if not ok:
        sys.exit("peers disagree; not timing")
    return diffs


# ---- timing
def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def bench(scenario, lib, filters, steps, run, note):
    """run(n) runs the peer over the first n steps and returns its final means (or None)."""
    pilot = max(10, steps // 100)
    t_pilot, _ = timed(lambda: run(pilot))            # also the warm-up
    per_step = t_pilot / pilot
    if per_step * steps <= FULL_RUN_LIMIT_S:
        n = steps
    else:
        n = max(pilot, min(steps // 10, int(PREFIX_TARGET_S / per_step)))
    repeat = int(max(1, min(MAX_REPEAT, (3 * PREFIX_TARGET_S) // max(per_step * n, 1e-9))))
    ts, out = [], None
    for _ in range(repeat):
        t, out = timed(lambda: run(n))
        ts.append(t)
    med = float(np.median(ts))
    ns = med / (filters * n) * 1e9
    rate = filters * n / med
    timed_what = f"all {steps} steps" if n == steps else f"first {n} of {steps} steps, scaled"
    full_s = med * steps / n
    print(f"{scenario:22s} {lib:36s} median {med:8.3f} s of {repeat}  {ns:8.1f} ns/filter-step "
          f"{rate / 1e6:7.3f} M filter-steps/s  ({timed_what}; full run {full_s:.1f} s)", flush=True)
    result = dict(scenario=scenario, lib=lib, filters=filters, steps=steps, steps_timed=n, repeat=repeat,
                  median_s=med, min_s=float(min(ts)), times_s=ts, pilot_steps=pilot, pilot_s=t_pilot,
                  full_run_s_scaled=full_s, ns_per_filter_step=ns, filter_steps_per_s=rate, note=note)
    return result, out


def main():
    info = dict(python=sys.version.split()[0], platform=platform.platform(), numpy=np.__version__,
                simdkalman=package_version("simdkalman"), filterpy=filterpy.__version__,
                env={k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")},
                threadpools=[{k: d[k] for k in ("internal_api", "version", "num_threads")} for d in threadpool_info()],
                loadavg_at_start=os.getloadavg(), seed=SEED,
                model=dict(dt=DT, q=Q_PSD, r=R_VAR, x0=X0.tolist(), P0="I4"))
    print(f"python {info['python']}, numpy {info['numpy']}, simdkalman {info['simdkalman']}, "
          f"filterpy {info['filterpy']}; env {info['env']}; "
          f"load average at start {info['loadavg_at_start'][0]:.2f}")
    threadpool_limits(1)
    print("conventions: update with y_t then predict; prior N(0, I4); numpy peer in the Joseph form, "
          "simdkalman in its standard form P - K C P (inv(S), NaN check)")
    checks = agreement_check()

    results = []
    for scenario, filters, steps in SCENARIOS:
        ys = measurements(filters, steps)                        # (steps, filters, 2)
        ys_by_filter = np.ascontiguousarray(ys.transpose(1, 0, 2))  # (filters, steps, 2) for compute
        r_np, x_np = bench(scenario, "numpy batch (Joseph)", filters, steps,
                           lambda n: numpy_bank(ys[:n])[0], "matmul over the batch, np.linalg.solve, Joseph form")
        r_c, _ = bench(scenario, "simdkalman compute(filtered)", filters, steps,
                       lambda n: (simdkalman_compute(ys_by_filter[:, :n]), None)[1],
                       "standard form; stores every step's filtered mean and covariance")
        r_l, x_l = bench(scenario, "simdkalman update+predict_next loop", filters, steps,
                         lambda n: simdkalman_loop(ys[:n])[0], "standard form; current state only")
        # the two peers that keep x_{n|n-1} should agree at scale too, when they ran the same steps
        if r_np["steps_timed"] == r_l["steps_timed"]:
            rel = float(np.abs(x_np - x_l).max() / np.abs(x_np).max())
            print(f"{'':22s} final means, numpy vs simdkalman loop after {r_np['steps_timed']} steps: "
                  f"max |diff| / max |x| = {rel:.1e}")
            r_l["final_mean_rel_diff_vs_numpy"] = rel
        results += [r_np, r_c, r_l]
        del ys, ys_by_filter

    os.makedirs(RES, exist_ok=True)
    path = os.path.join(RES, f"bank_peers_{TAG}.json")
    with open(path, "w") as f:
        json.dump(dict(info=info, agreement_5x50=checks, results=results), f, indent=1)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
