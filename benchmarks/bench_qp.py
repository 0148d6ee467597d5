"""Dense QP speed: microseconds per solve of ``shipland.numerics.qp.solve_qp_into`` against daqp
and quadprog on the same instances (3-4 variables, 4-30 rows, feasible, a few rows active).

Ours is timed twice: called in a compiled loop (the closed loop's case: no Python in between)
and called from Python one instance at a time (the numba dispatcher unboxes the work arrays on
every call). daqp and quadprog are called from Python, their natural use; daqp's own C timers
(``solve_time``, and ``setup_time + solve_time``: the factorisation of H and the transformed
rows are set up on every call) are printed beside it.

    python benchmarks/bench_qp.py [--repeat 5] [--instances 2000]

Timings are medians over repeats; the machine's load is printed beside them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from ctypes import c_int

import daqp
import numpy as np
import quadprog
from numba import njit

from shipland.numerics.qp import QP_OPTIMAL, make_qp_work, solve_qp_into

SIZES = [(3, 4), (3, 8), (3, 16), (3, 30), (4, 4), (4, 8), (4, 16), (4, 30)]


@njit(_nrt=False)
def _solve_all(hessians, linears, rows, bounds, m, work, xs) -> int:
    """Solve every instance in turn; returns how many were not optimal."""
    failed = 0
    for k in range(hessians.shape[0]):
        if solve_qp_into(hessians[k], linears[k], rows[k], bounds[k], m, work, xs[k]) != QP_OPTIMAL:
            failed += 1
    return failed


def _instances(n: int, m: int, count: int, seed: int):
    """Well-conditioned SPD Hessians, unit rows around a feasible origin and an unconstrained
    minimum a few units out, so that a few rows are active."""
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(count, n, n))
    h = g @ g.transpose(0, 2, 1) / n + np.eye(n)
    x_unc = rng.normal(size=(count, n)) * 2.0
    f = -np.einsum("kij,kj->ki", h, x_unc)
    a = rng.normal(size=(count, m, n))
    a /= np.linalg.norm(a, axis=2)[:, :, None]
    b = rng.uniform(0.2, 2.0, size=(count, m))
    return h, f, a, b


def _median_us(fn, repeat: int, count: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) / count * 1e6)
    return statistics.median(times)


def _measure(n: int, m: int, count: int, repeat: int) -> dict[str, float]:
    h, f, a, b = _instances(n, m, count, seed=100 * n + m)
    work = make_qp_work(n, m)
    xs = np.empty((count, n))
    assert _solve_all(h, f, a, b, m, work, xs) == 0  # compile, and all are feasible
    active = 0
    for k in range(count):
        solve_qp_into(h[k], f[k], a[k], b[k], m, work, xs[k])
        active += work.n_active[0]
    ours_loop = _median_us(lambda: _solve_all(h, f, a, b, m, work, xs), repeat, count)

    def ours_python():
        for k in range(count):
            solve_qp_into(h[k], f[k], a[k], b[k], m, work, xs[k])

    ours_py = _median_us(ours_python, repeat, count)

    blower = np.full(m, -1e30)
    sense = np.zeros(m, dtype=c_int)
    c_t = [np.ascontiguousarray(-a[k].T) for k in range(count)]
    minus_f, minus_b = -f, -b
    daqp_solve, daqp_setup = [], []

    def run_daqp():
        daqp_solve.clear()
        daqp_setup.clear()
        for k in range(count):
            info = daqp.solve(h[k], f[k], a[k], b[k], blower, sense)[3]
            daqp_solve.append(info["solve_time"])
            daqp_setup.append(info["setup_time"])

    def run_quadprog():
        for k in range(count):
            quadprog.solve_qp(h[k], minus_f[k], c_t[k], minus_b[k])

    daqp_us = _median_us(run_daqp, repeat, count)
    quadprog_us = _median_us(run_quadprog, repeat, count)
    for k in range(0, count, 97):  # the same answers
        x_d = daqp.solve(h[k], f[k], a[k], b[k], blower, sense)[0]
        x_q = quadprog.solve_qp(h[k], minus_f[k], c_t[k], minus_b[k])[0]
        assert np.allclose(xs[k], x_d, atol=1e-7) and np.allclose(xs[k], x_q, atol=1e-7)
    return {"ours_loop": ours_loop, "ours_py": ours_py, "daqp": daqp_us,
            "daqp_solve": statistics.mean(daqp_solve) * 1e6,
            "daqp_c": (statistics.mean(daqp_solve) + statistics.mean(daqp_setup)) * 1e6,
            "quadprog": quadprog_us,
            "active": active / count}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--instances", type=int, default=2000)
    args = ap.parse_args()
    load = os.getloadavg()[0]
    print(f"machine load (1 min): {load:.2f} on {os.cpu_count()} cores")
    print("us per solve (median of repeats; daqp's own C timers: mean solve_time, and"
          " setup_time + solve_time); ratios: their time / ours in a compiled loop")
    head = (f"{'n':>2} {'m':>3} {'active':>6} | {'ours loop':>9} {'ours py':>8} | {'daqp':>6} "
            f"{'C solve':>7} {'C all':>6} | {'quadprog':>8} | {'daqp/ours':>9} "
            f"{'C all/ours':>10} {'qp/ours':>7}")
    print(head)
    print("-" * len(head))
    for n, m in SIZES:
        r = _measure(n, m, args.instances, args.repeat)
        print(f"{n:>2} {m:>3} {r['active']:>6.2f} | {r['ours_loop']:>9.3f} {r['ours_py']:>8.2f} "
              f"| {r['daqp']:>6.2f} {r['daqp_solve']:>7.2f} {r['daqp_c']:>6.2f} | "
              f"{r['quadprog']:>8.2f} | {r['daqp'] / r['ours_loop']:>9.1f} "
              f"{r['daqp_c'] / r['ours_loop']:>10.1f} {r['quadprog'] / r['ours_loop']:>7.1f}")


if __name__ == "__main__":
    main()
