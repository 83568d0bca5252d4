#!/usr/bin/env python3
"""Dormand-Prince (softstep) against SciPy's solve_ivp(method="RK45") on the Brusselator.

    y1' = 1 + y1^2 y2 - 4 y1,  y2' = 3 y1 - y1^2 y2,  y(0) = (1.5, 3),  reference y(20) =
    (0.4986370712683478, 4.596780349452011).

For tolerances rtol = atol = 1e-3 ... 1e-12 both solvers report right-hand-side evaluations and
the Euclidean error at t = 20. Because equal tolerances need not give equal errors, the
comparison is made at the same *achieved* error: for each softstep point, SciPy's evaluations at
that error are interpolated (log-log) along SciPy's own work-precision curve. Ratio < 1 means
softstep needed fewer evaluations. A benchmark, not a test: the product does not depend on SciPy
(this script installs it with pip if it is missing).

Usage: scripts/bench-brusselator.py [--json]
"""

import json
import math
import os
import subprocess
import sys

REF = (0.4986370712683478, 4.596780349452011)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scipy_points():
    try:
        from scipy.integrate import solve_ivp
    except ImportError:
        subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "scipy"])
        from scipy.integrate import solve_ivp

    def f(t, y):
        y1, y2 = y
        return [1.0 + y1 * y1 * y2 - 4.0 * y1, 3.0 * y1 - y1 * y1 * y2]

    pts = []
    for k in range(3, 13):
        tol = 10.0 ** -k
        sol = solve_ivp(f, (0.0, 20.0), [1.5, 3.0], method="RK45", rtol=tol, atol=tol)
        y = sol.y[:, -1]
        err = math.hypot(y[0] - REF[0], y[1] - REF[1])
        pts.append({"tol": tol, "evaluations": int(sol.nfev), "error": err})
    return pts


def softstep_points():
    out = subprocess.run(
        ["cargo", "run", "-q", "--release", "-p", "softstep", "--example", "work_precision", "dormand-prince"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def interpolate_evals(curve, err):
    """SciPy evaluations at achieved error `err`, log-log interpolated along its curve."""
    pts = sorted(((p["error"], p["evaluations"]) for p in curve), reverse=True)
    for (e0, n0), (e1, n1) in zip(pts, pts[1:]):
        if e1 <= err <= e0 and e0 > e1:
            s = (math.log(err) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(n0) + s * (math.log(n1) - math.log(n0)))
    return None


def main():
    sp = scipy_points()
    ss = softstep_points()
    rows = []
    for p, q in zip(ss, sp):
        at_same = interpolate_evals(sp, p["error"])
        rows.append({
            "tol": p["tol"],
            "softstep_evaluations": p["evaluations"], "softstep_error": p["error"],
            "scipy_evaluations": q["evaluations"], "scipy_error": q["error"],
            "scipy_evaluations_at_softstep_error": at_same,
            "ratio": (p["evaluations"] / at_same) if at_same else None,
        })
    if "--json" in sys.argv:
        print(json.dumps(rows, indent=2))
        return
    print("Brusselator to t = 20, rtol = atol = tol; evaluations of f and Euclidean error at t = 20")
    print(f"{'tol':>7} | {'softstep DP5':>12} {'error':>9} | {'SciPy RK45':>10} {'error':>9} | "
          f"{'SciPy @ same error':>18} {'ratio':>6}")
    for r in rows:
        same = f"{r['scipy_evaluations_at_softstep_error']:.0f}" if r["ratio"] else "n/a"
        ratio = f"{r['ratio']:.3f}" if r["ratio"] else "n/a"
        print(f"{r['tol']:7.0e} | {r['softstep_evaluations']:12d} {r['softstep_error']:9.2e} | "
              f"{r['scipy_evaluations']:10d} {r['scipy_error']:9.2e} | {same:>18} {ratio:>6}")
    ratios = [r["ratio"] for r in rows if r["ratio"]]
    worst = max(ratios) if ratios else float("nan")
    print(f"worst ratio (softstep / SciPy at the same error): {worst:.3f}"
          + ("  -> dormand-prince needs no more evaluations" if worst <= 1.0 else "  -> MORE evaluations"))


if __name__ == "__main__":
    main()
