#!/usr/bin/env python3
"""Times one predict + update of the paper model in filterpy 2.0, configured as in
make_fixtures.py, on the fixture scenario: the median over 300 steps, repeated 5 times.

    .venv/bin/python ukf/reference/bench_filterpy.py
"""
import statistics
import time

import numpy as np

import make_fixtures as mf


def main():
    rows = mf.scenario()
    medians = []
    for _ in range(5):
        points = mf.MerweScaledSigmaPoints(30, alpha=1e-3, beta=2.0, kappa=0.0, sqrt_method=mf.sqrt_fn)
        ukf = mf.UnscentedKalmanFilter(dim_x=30, dim_z=21, dt=mf.DT, hx=mf.hx, fx=mf.fx, points=points)
        ukf.x = np.zeros(30)
        ukf.P = np.eye(30) * 0.01
        ukf.Q = np.eye(30) * 100.0
        ukf.R = np.eye(21) * 0.01
        times = []
        for row in rows[1:]:
            omega = [np.array([row[f"omega_{name}_{a}"] for a in "xyz"]) for name in mf.BODIES]
            z = np.array([row[f"z_{name}_{c}"] for name in mf.BODIES for c in ("px", "py", "pz", "qw", "qx", "qy", "qz")])
            t0 = time.perf_counter()
            ukf.predict(dt=mf.DT, omega=omega)
            ukf.update(z)
            times.append(time.perf_counter() - t0)
        medians.append(statistics.median(times))
    print(f"filterpy paper model, one predict + update: median {statistics.median(medians) * 1e6:.0f} us")


if __name__ == "__main__":
    main()
