#!/usr/bin/env python3
"""Time filterpy's extended and unscented Kalman filters on vesta's robot benchmark.

Usage (one thread, as the shared kit runs its peers):
  env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
      ~/.cache/vesta-peers/venv/bin/python benches/peers/nonlinear_peers.py [tag]
It needs the shared kit's venv (bash ../shared/peers/setup.sh; filterpy 2.0). Results go
to $PEERS_WORK/results/nonlinear_peers_<tag>.json (PEERS_WORK defaults to
~/.cache/vesta-peers; tag defaults to run1).

The scenario is benches/nonlinear.rs's: the unicycle robot of
tests/fixtures/make_nonlinear_fixtures.py (3 states, dt 0.1, input [1 + 0.2 sin(0.05 k),
0.4]), range and bearing to the landmarks (-2, 3) and (3, -2) (4 components), the EKF
and the Merwe UKF (alpha 0.5, beta 2, kappa 0) with the angle functions, 1,000 steps of
one prediction and one update each. The models, filters and simulation are imported
from that script, so that the filters timed are the ones the fixture tests compare
vesta against. Timing: a warm-up run, then the median of 5 runs of the 1,000 steps.
"""
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tests", "fixtures"))
import make_nonlinear_fixtures as fx  # noqa: E402
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter  # noqa: E402

STEPS = 1000
RUNS = 5


def scenario():
    rng = np.random.default_rng(15)
    x = np.array([0.0, 0.0, np.pi - 0.5])
    out = []
    for k in range(STEPS):
        u = np.array([1.0 + 0.2 * np.sin(0.05 * k), 0.4])
        x = fx.f_robot(x, u) + rng.normal(size=3) * np.sqrt(fx.Q_DIAG * fx.DT)
        x[2] = fx.wrap(x[2])
        z = fx.h_robot(x) + rng.normal(size=4) * np.sqrt(np.tile(fx.R_DIAG, 2))
        z[1], z[3] = fx.wrap(z[1]), fx.wrap(z[3])
        out.append((u, z))
    return out


def filters():
    x0 = np.array([0.0, 0.0, np.pi - 0.5])
    p0 = np.diag([0.01, 0.01, 0.005])
    Q = np.diag(fx.Q_DIAG * fx.DT)
    R = np.diag(np.tile(fx.R_DIAG, 2))

    def ekf_make():
        ekf = fx.RobotEKF(dim_x=3, dim_z=4)
        ekf.x, ekf.P, ekf.Q, ekf.R = x0.copy(), p0.copy(), Q, R
        return ekf

    def ekf_step(ekf, u, z):
        ekf.F = fx.F_robot(ekf.x, u)
        ekf.predict(u=u)
        ekf.update(z, HJacobian=fx.H_robot, Hx=fx.h_robot, residual=fx.residual_z)
        ekf.x[2] = fx.wrap(ekf.x[2])

    def ukf_make():
        pts = MerweScaledSigmaPoints(3, alpha=fx.ALPHA, beta=fx.BETA, kappa=fx.KAPPA, subtract=fx.residual_x)
        ukf = UnscentedKalmanFilter(dim_x=3, dim_z=4, dt=fx.DT, hx=fx.h_robot, fx=lambda x, dt, u: fx.f_robot(x, u),
                                    points=pts, x_mean_fn=fx.state_mean, z_mean_fn=fx.z_mean,
                                    residual_x=fx.residual_x, residual_z=fx.residual_z, state_add=fx.state_add)
        ukf.x, ukf.P, ukf.Q, ukf.R = x0.copy(), p0.copy(), Q, R
        return ukf

    def ukf_step(ukf, u, z):
        ukf.predict(u=u)
        ukf.update(z)

    return {"filterpy ExtendedKalmanFilter": (ekf_make, ekf_step),
            "filterpy UnscentedKalmanFilter": (ukf_make, ukf_step)}


def main():
    tag = sys.argv[1] if len(sys.argv) > 1 else "run1"
    data = scenario()
    results = {}
    for name, (make, step) in filters().items():
        times = []
        for r in range(RUNS + 1):
            f = make()
            t = time.perf_counter()
            for u, z in data:
                step(f, u, z)
            if r > 0:  # the first run is the warm-up
                times.append(time.perf_counter() - t)
        med = statistics.median(times)
        results[name] = {"median_s": med, "us_per_step": med / STEPS * 1e6, "runs": times}
        print(f"{name:34s} {med * 1e3:8.1f} ms per {STEPS} steps = {med / STEPS * 1e6:7.1f} us/step")
    work = os.environ.get("PEERS_WORK", os.path.expanduser("~/.cache/vesta-peers"))
    out = os.path.join(work, "results", f"nonlinear_peers_{tag}.json")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as fh:
        json.dump({"tag": tag, "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                   "machine": platform.processor() or platform.machine(), "steps": STEPS, "results": results}, fh, indent=1)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
