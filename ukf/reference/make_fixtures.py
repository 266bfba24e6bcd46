#!/usr/bin/env python3
"""Reference data for hrc-ukf's paper tracker, made with filterpy 2.0.

Writes, under ukf/tests/fixtures/:
  scenario.csv                 a 300-step scenario in ukf-replay's input format (k = 0 holds
                               the initial pose; omega_<b>_* is the body-frame rate over the
                               interval ending at step k; z_<b>_* the measured pose)
  paper_filterpy.csv           filterpy's posterior x and diag(P) at every step k >= 1 for the
                               paper model, in ukf-replay's output format
  paper_normalised_filterpy.csv  the same for the paper-normalised variant
  tight_q_filterpy.csv, tight_q_normalised_filterpy.csv  both variants with Q = 1e-4 I
  sigma_points.csv             filterpy's Merwe, Julier and simplex points and weights (n = 4)

filterpy is configured as the paper describes: 30 states (parcel, left hand, right hand; each
p, v, q (w, x, y, z)), 21 measurements, fx: p' = p + v dt, v' = v, q' = q + 0.5 dt q x [0, w],
hx: positions and quaternions, Q = 100 I, R = 0.01 I, P0 = 0.01 I, MerweScaledSigmaPoints(30,
alpha=1e-3, beta=2, kappa=0) whose sqrt_method symmetrises its argument, adds 1e-8 I, and on a
failed Cholesky factorisation rebuilds it from its eigendecomposition with eigenvalues clipped
at 1e-8. The paper-normalised variant normalises each quaternion of x after predict and
re-draws the sigma points from it before update.

    python3 -m venv .venv && .venv/bin/pip install filterpy==2.0.0 numpy scipy
    .venv/bin/python ukf/reference/make_fixtures.py
"""
from pathlib import Path

import numpy as np
import scipy.linalg
from filterpy.kalman import JulierSigmaPoints, MerweScaledSigmaPoints, SimplexSigmaPoints, UnscentedKalmanFilter

BODIES = ["parcel", "lhand", "rhand"]
DT = 1.0 / 30.0
STEPS = 300
OUT = Path(__file__).resolve().parent.parent / "tests" / "fixtures"
JITTER = 1e-8
FLOOR = 1e-8


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def qexp(v):
    theta = np.linalg.norm(v)
    if theta < 1e-12:
        return np.array([1.0, *(0.5 * v)])
    return np.array([np.cos(theta / 2), *(np.sin(theta / 2) * v / theta)])


def sqrt_fn(m):
    """Symmetrise, add the jitter, factorise; repair by clipping eigenvalues on failure."""
    n = m.shape[0]
    a = 0.5 * (m + m.T) + JITTER * np.eye(n)
    try:
        return scipy.linalg.cholesky(a)
    except np.linalg.LinAlgError:
        w, v = np.linalg.eigh(a)
        a = (v * np.maximum(w, FLOOR)) @ v.T
        return scipy.linalg.cholesky(0.5 * (a + a.T))


def fx(x, dt, omega):
    out = np.empty(30)
    for b in range(3):
        s = x[10 * b: 10 * b + 10]
        o = out[10 * b: 10 * b + 10]
        o[0:3] = s[0:3] + s[3:6] * dt
        o[3:6] = s[3:6]
        w = omega[b]
        d = qmul(s[6:10], np.array([0.0, w[0], w[1], w[2]]))
        o[6:10] = s[6:10] + 0.5 * dt * d
    return out


def hx(x):
    return np.concatenate([np.concatenate([x[10 * b: 10 * b + 3], x[10 * b + 6: 10 * b + 10]]) for b in range(3)])


def scenario():
    """Smooth lifting-like motions with turning wrists; noisy measurements; fixed seed."""
    rng = np.random.default_rng(20261214)
    rows = []
    q = [qexp(np.array(v)) for v in ([0.0, 0.0, 0.3], [0.2, -0.1, 0.0], [-0.2, 0.1, 0.5])]
    for k in range(STEPS + 1):
        t = k * DT
        row = {"k": k}
        for b, name in enumerate(BODIES):
            phase = 0.7 * b
            p = np.array([
                0.5 + 0.15 * np.sin(0.8 * t + phase) + 0.05 * b,
                0.2 * b - 0.2 + 0.1 * np.cos(1.1 * t + phase),
                0.8 + 0.25 * (1 - np.cos(0.6 * t + phase)),
            ])
            omega = np.array([0.6 * np.sin(0.9 * t + phase), 0.4 * np.cos(0.5 * t), 0.8 + 0.3 * np.sin(1.3 * t + phase)])
            if k > 0:
                q[b] = qmul(q[b], qexp(omega * DT))
            zp = p + rng.normal(0.0, 0.005, 3)
            zq = qmul(q[b], qexp(rng.normal(0.0, 0.01, 3)))
            for axis, value in zip("xyz", omega if k > 0 else np.zeros(3)):
                row[f"omega_{name}_{axis}"] = value
            for c, value in zip(["px", "py", "pz"], zp):
                row[f"z_{name}_{c}"] = value
            for c, value in zip(["qw", "qx", "qy", "qz"], zq):
                row[f"z_{name}_{c}"] = value
        rows.append(row)
    return rows


def run(rows, normalise, q=100.0):
    points = MerweScaledSigmaPoints(30, alpha=1e-3, beta=2.0, kappa=0.0, sqrt_method=sqrt_fn)
    ukf = UnscentedKalmanFilter(dim_x=30, dim_z=21, dt=DT, hx=hx, fx=fx, points=points)
    x0 = np.zeros(30)
    for b, name in enumerate(BODIES):
        x0[10 * b: 10 * b + 3] = [rows[0][f"z_{name}_{c}"] for c in ("px", "py", "pz")]
        x0[10 * b + 6: 10 * b + 10] = [rows[0][f"z_{name}_{c}"] for c in ("qw", "qx", "qy", "qz")]
    ukf.x = x0
    ukf.P = np.eye(30) * 0.01
    ukf.Q = np.eye(30) * q
    ukf.R = np.eye(21) * 0.01
    out = []
    for row in rows[1:]:
        omega = [np.array([row[f"omega_{name}_{a}"] for a in "xyz"]) for name in BODIES]
        z = np.array([row[f"z_{name}_{c}"] for name in BODIES for c in ("px", "py", "pz", "qw", "qx", "qy", "qz")])
        ukf.predict(dt=DT, omega=omega)
        if normalise:
            for b in range(3):
                q = ukf.x[10 * b + 6: 10 * b + 10]
                ukf.x[10 * b + 6: 10 * b + 10] = q / np.linalg.norm(q)
            ukf.sigmas_f = points.sigma_points(ukf.x, ukf.P)
        ukf.update(z)
        out.append((row["k"], ukf.x.copy(), np.diag(ukf.P).copy()))
    return out


def write_output(path, results):
    comps = ["px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz"]
    header = ["k"] + [f"xpost_{b}_{c}" for b in BODIES for c in comps] + [f"Ppost_{b}_{c}" for b in BODIES for c in comps]
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for k, x, p in results:
            f.write(",".join([str(k)] + [f"{v:.17g}" for v in x] + [f"{v:.17g}" for v in p]) + "\n")


def sigma_fixture():
    """filterpy's points and weights of each set for one x and P (n = 4): set, kind, index, values."""
    x = np.array([1.0, -2.0, 0.5, 3.0])
    a = np.array([[2.0, 0.3, 0.0, 0.1], [0.3, 1.0, 0.2, 0.0], [0.0, 0.2, 0.5, 0.05], [0.1, 0.0, 0.05, 0.8]])
    sets = {
        "merwe": MerweScaledSigmaPoints(4, alpha=0.1, beta=2.0, kappa=1.0),
        "julier": JulierSigmaPoints(4, kappa=2.0),
        "simplex": SimplexSigmaPoints(4),
    }
    lines = []
    for name, points in sets.items():
        for i, s in enumerate(points.sigma_points(x, a)):
            lines.append(",".join([name, "sigma", str(i)] + [f"{v:.17g}" for v in s]))
        lines.append(",".join([name, "wm", "0"] + [f"{v:.17g}" for v in points.Wm]))
        lines.append(",".join([name, "wc", "0"] + [f"{v:.17g}" for v in points.Wc]))
    (OUT / "sigma_points.csv").write_text("\n".join(lines) + "\n")


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    sigma_fixture()
    rows = scenario()
    header = list(rows[0].keys())
    with open(OUT / "scenario.csv", "w") as f:
        f.write(",".join(header) + "\n")
        for row in rows:
            f.write(",".join(str(row["k"]) if h == "k" else f"{row[h]:.17g}" for h in header) + "\n")
    write_output(OUT / "paper_filterpy.csv", run(rows, normalise=False))
    write_output(OUT / "paper_normalised_filterpy.csv", run(rows, normalise=True))
    # With the paper's Q = 100 I the update all but copies the measurement, so the two
    # variants differ by ~2e-8; a tight Q makes the prediction, and the normalisation, count.
    write_output(OUT / "tight_q_filterpy.csv", run(rows, normalise=False, q=1e-4))
    write_output(OUT / "tight_q_normalised_filterpy.csv", run(rows, normalise=True, q=1e-4))
    print(f"wrote {OUT}/scenario.csv and four filterpy results")


if __name__ == "__main__":
    main()
