#!/usr/bin/env python3
"""Reference data for hrc-ukf's `noise::q_discrete_white_noise`, made with filterpy 2.0.

Writes ukf/tests/fixtures/q_discrete_white_noise.json: a list of cases, each with filterpy's
arguments (dim, dt, var, block_size, order_by_dim) and the matrix that
`filterpy.common.Q_discrete_white_noise` returns for them, by rows, every float written with
Python's repr (it reads back to the same bits).

    python3 -m venv /work/venv-ukf && /work/venv-ukf/bin/pip install filterpy==2.0.0 numpy scipy
    /work/venv-ukf/bin/python ukf/reference/make_noise_fixture.py
"""
import json
from pathlib import Path

import filterpy
from filterpy.common import Q_discrete_white_noise

OUT = Path(__file__).resolve().parent.parent / "tests" / "fixtures" / "q_discrete_white_noise.json"

CASES = [
    (dim, dt, var, block_size, order_by_dim)
    for dim in (2, 3, 4)
    for (dt, var) in ((1.0 / 30.0, 1.0), (0.1, 0.13), (2.5, 100.0))
    for block_size in (1, 2, 3)
    for order_by_dim in (True, False)
]


def main():
    cases = []
    for dim, dt, var, block_size, order_by_dim in CASES:
        q = Q_discrete_white_noise(dim, dt=dt, var=var, block_size=block_size, order_by_dim=order_by_dim)
        cases.append({
            "dim": dim,
            "dt": dt,
            "var": var,
            "block_size": block_size,
            "order_by_dim": order_by_dim,
            "q": [[float(v) for v in row] for row in q],
        })
    # One case a line, so that a diff of the fixture shows which case changed.
    lines = ",\n".join("  " + json.dumps(c, separators=(",", ":")) for c in cases)
    OUT.write_text(f'{{"filterpy": "{filterpy.__version__}", "cases": [\n{lines}\n]}}\n')
    print(f"{OUT}: {len(cases)} cases")


if __name__ == "__main__":
    main()
