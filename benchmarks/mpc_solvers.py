"""Which QP solver for the MPC MCAs? DAQP vs OSQP on the same per-step QPs, in one run.

Records the parameter vectors θ of every QP that exMPCFK and MPC* solve along the default
track (k = 0.4, default presets), then re-solves that exact sequence with
  * DAQP (dual active set; H factored once, linear term and bounds updated, warm start) — ours,
  * OSQP (ADMM; set up once, q/l/u updated, warm start), at tight tolerances,
and prints JSON: median/p99 µs per solve and the largest difference of the solutions.

    python benchmarks/mpc_solvers.py        (needs: pip install osqp)
"""

from __future__ import annotations

import json
import time

import numpy as np
import scipy.sparse as sp

from mcas.algorithms import exmpcfk, mpc
from mcas.blocks import linear_mpc
from mcas.motion import scale
from mcas.tracks import get_track


def record_thetas(spec) -> tuple[linear_mpc.ParametricQP, list[np.ndarray], list[np.ndarray]]:
    thetas, sols, qps = [], [], []
    original = linear_mpc.OnlineQP.solve

    def spy(self, theta):
        U = original(self, theta)
        thetas.append(np.array(theta, float))
        sols.append(np.array(U, float))
        qps.append(self.qp)
        return U

    linear_mpc.OnlineQP.solve = spy
    target = scale(get_track("s-curve"), 0.4)
    try:  # the stepper: the QPs of ``run`` in the same order, each through OnlineQP.solve
        stepper = spec.stepper(spec.params_type(), target.Ts)
        for f_y in target.f_y:
            stepper.step(float(f_y))
    finally:
        linear_mpc.OnlineQP.solve = original
    return qps[0], thetas, sols


def time_daqp(qp, thetas) -> tuple[list[float], list[np.ndarray]]:
    solver = linear_mpc.OnlineQP(qp)
    times, out = [], []
    for th in thetas:
        t0 = time.perf_counter()
        out.append(solver.solve(th))
        times.append(time.perf_counter() - t0)
    return times, out


def time_osqp(qp, thetas) -> tuple[list[float], list[np.ndarray]]:
    import osqp

    m = osqp.OSQP()
    lo = np.where(np.isfinite(qp.lo), qp.lo, -np.inf)
    hi = np.where(np.isfinite(qp.hi), qp.hi, np.inf)
    m.setup(P=sp.csc_matrix(np.triu(qp.H)), q=np.zeros(qp.n_U), A=sp.csc_matrix(qp.A), l=lo, u=hi,
            eps_abs=1e-9, eps_rel=1e-9, max_iter=20000, polishing=False, verbose=False, warm_starting=True)
    times, out = [], []
    for th in thetas:
        shift = qp.L @ th
        t0 = time.perf_counter()
        m.update(q=qp.F @ th, l=lo - shift, u=hi - shift)
        res = m.solve()
        times.append(time.perf_counter() - t0)
        out.append(np.asarray(res.x))
    return times, out


def stats(times: list[float]) -> dict[str, float]:
    a = np.asarray(times) * 1e6
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "solves": int(a.size)}


def main() -> None:
    out = {}
    for spec in (exmpcfk.SPEC, mpc.SPEC):
        qp, thetas, _ = record_thetas(spec)
        t_d, u_d = time_daqp(qp, thetas)
        t_o, u_o = time_osqp(qp, thetas)
        diff = max(float(np.abs(a - b).max()) for a, b in zip(u_d, u_o, strict=True))
        out[spec.name] = {"variables": qp.n_U, "constraints": int(qp.A.shape[0]), "daqp": stats(t_d),
                          "osqp": stats(t_o), "max_abs_solution_diff": diff}
    print(json.dumps({"benchmark": "mpc_solvers", "results": out}, indent=2))


if __name__ == "__main__":
    main()
