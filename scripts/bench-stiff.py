#!/usr/bin/env python3
"""radau5 (softstep) against SciPy's solve_ivp(method="Radau") on four stiff problems.

Robertson to t = 1e11, Van der Pol (Hairer's scaled form, eps = 1e-6) to t = 2, HIRES to
t = 321.8122 and the Brusselator line (N = 40, alpha = 1/50) to t = 10: the same equations,
starts, analytic Jacobians and error measure (the largest |y - y_ref| / (|y_ref| + s) over the
components, s the problem's atol per unit rtol) as `crates/softstep/src/lab/stiff.rs`, and the same
reference end states (the published ones for Robertson and HIRES; softstep's radau5 at rtol 1e-12,
which SciPy at rtol 1e-12 confirms, for the other two).

For each softstep point (rtol = 1e-2 ... 1e-10) SciPy's right-hand-side evaluations, Jacobians and
LU factorisations at the same *achieved* error are interpolated (log-log) along SciPy's own
work-precision curve (rtol = 1e-2 ... 1e-12). Ratios < 1: softstep needed less. SciPy does not
count the evaluations of finite-difference Jacobians in nfev; both sides here use analytic
Jacobians, so the counts compare like with like. softstep counts the real and the complex LU of a
factorisation as two, as SciPy's nlu does.

SciPy is installed into a venv under target/ on first use (a benchmark, not a test: the product
does not depend on SciPy).

Usage: scripts/bench-stiff.py [--json]   (BENCH_STIFF_SCIPY_CACHE=file keeps SciPy's curves there)
"""

import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "bench-venv")


def in_venv():
    """Re-runs this script under target/bench-venv's Python, with SciPy installed there."""
    py = os.path.join(VENV, "bin", "python3")
    if os.path.realpath(sys.prefix) == os.path.realpath(VENV):
        return
    if not os.path.exists(py):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
    if subprocess.call([py, "-c", "import scipy"], stderr=subprocess.DEVNULL) != 0:
        subprocess.check_call([py, "-m", "pip", "install", "-q", "scipy"])
    os.execv(py, [py] + sys.argv)


def problems():
    import numpy as np

    def rober(t, y):
        a, b, c = y
        d0 = -0.04 * a + 1e4 * b * c
        d2 = 3e7 * b * b
        return [d0, -d0 - d2, d2]

    def rober_j(t, y):
        _, b, c = y
        return [[-0.04, 1e4 * c, 1e4 * b], [0.04, -1e4 * c - 6e7 * b, -1e4 * b], [0.0, 6e7 * b, 0.0]]

    eps = 1e-6

    def vdp(t, y):
        return [y[1], ((1 - y[0] ** 2) * y[1] - y[0]) / eps]

    def vdp_j(t, y):
        return [[0.0, 1.0], [(-2 * y[0] * y[1] - 1) / eps, (1 - y[0] ** 2) / eps]]

    def hires(t, y):
        d = np.empty(8)
        d[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007
        d[1] = 1.71 * y[0] - 8.75 * y[1]
        d[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4]
        d[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3]
        d[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6]
        d[5] = -280 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6]
        d[6] = 280 * y[5] * y[7] - 1.81 * y[6]
        d[7] = -d[6]
        return d

    def hires_j(t, y):
        j = np.zeros((8, 8))
        for (i, k, v) in [(0, 0, -1.71), (0, 1, 0.43), (0, 2, 8.32), (1, 0, 1.71), (1, 1, -8.75),
                          (2, 2, -10.03), (2, 3, 0.43), (2, 4, 0.035), (3, 1, 8.32), (3, 2, 1.71),
                          (3, 3, -1.12), (4, 4, -1.745), (4, 5, 0.43), (4, 6, 0.43), (5, 3, 0.69),
                          (5, 4, 1.71), (5, 6, 0.69), (6, 6, -1.81), (7, 6, 1.81)]:
            j[i, k] = v
        j[5, 5] = -280 * y[7] - 0.43
        j[5, 7] = -280 * y[5]
        j[6, 5] = 280 * y[7]
        j[6, 7] = 280 * y[5]
        j[7, 5] = -280 * y[7]
        j[7, 7] = -280 * y[5]
        return j

    n = 40
    c = (1 / 50) * (n + 1) ** 2

    def bruss(t, y):
        u, v = y[0::2], y[1::2]
        ul = np.concatenate(([1.0], u[:-1])); ur = np.concatenate((u[1:], [1.0]))
        vl = np.concatenate(([3.0], v[:-1])); vr = np.concatenate((v[1:], [3.0]))
        d = np.empty(2 * n)
        d[0::2] = 1 + u * u * v - 4 * u + c * (ul - 2 * u + ur)
        d[1::2] = 3 * u - u * u * v + c * (vl - 2 * v + vr)
        return d

    def bruss_j(t, y):
        j = np.zeros((2 * n, 2 * n))
        for i in range(n):
            u, v = y[2 * i], y[2 * i + 1]
            a, b = 2 * i, 2 * i + 1
            j[a, a] = 2 * u * v - 4 - 2 * c; j[a, b] = u * u
            j[b, a] = 3 - 2 * u * v; j[b, b] = -u * u - 2 * c
            if i > 0:
                j[a, a - 2] = c; j[b, b - 2] = c
            if i + 1 < n:
                j[a, a + 2] = c; j[b, b + 2] = c
        return j

    x = np.arange(1, n + 1) / (n + 1)
    y0b = np.empty(2 * n); y0b[0::2] = 1 + np.sin(2 * np.pi * x); y0b[1::2] = 3.0
    return {
        "robertson": (rober, rober_j, [1.0, 0.0, 0.0], 1e11, 1e-6),
        "van-der-pol": (vdp, vdp_j, [2.0, -0.66], 2.0, 1.0),
        "hires": (hires, hires_j, [1, 0, 0, 0, 0, 0, 0, 0.0057], 321.8122, 1e-4),
        "brusselator-line": (bruss, bruss_j, y0b, 10.0, 1.0),
    }


def softstep_points():
    out = subprocess.run(
        ["cargo", "run", "-q", "--release", "-p", "softstep", "--example", "stiff"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def reference_states():
    """The references softstep measures against (published, or its own rtol 1e-12 run)."""
    out = subprocess.run(
        ["cargo", "run", "-q", "--release", "-p", "softstep", "--example", "stiff", "--", "--references"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return {r["problem"]: r["y"] for r in map(json.loads, out.splitlines()) if r}


def scipy_curve(name, prob, ref):
    from scipy.integrate import solve_ivp
    f, jac, y0, t_end, scale = prob
    pts = []
    for k in range(2, 13):
        rtol = 10.0 ** -k
        sol = solve_ivp(f, (0.0, t_end), y0, method="Radau", jac=jac, rtol=rtol, atol=rtol * scale)
        y = sol.y[:, -1]
        err = max(abs(a - b) / (abs(b) + scale) for a, b in zip(y, ref))
        pts.append({"rtol": rtol, "error": err, "evaluations": int(sol.nfev), "jacobians": int(sol.njev),
                    "factorizations": int(sol.nlu), "success": bool(sol.success)})
    return pts


def at_error(curve, err, key):
    """SciPy's `key` at achieved error `err`, log-log interpolated along its curve (None outside)."""
    pts = sorted(((p["error"], p[key]) for p in curve if p["success"] and p["error"] > 0), reverse=True)
    for (e0, n0), (e1, n1) in zip(pts, pts[1:]):
        if e1 <= err <= e0 and e0 > e1:
            s = (math.log(err) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(max(n0, 1)) + s * (math.log(max(n1, 1)) - math.log(max(n0, 1))))
    return None


def main():
    in_venv()
    probs = problems()
    refs = reference_states()
    ours = softstep_points()
    rows = []
    cache = os.environ.get("BENCH_STIFF_SCIPY_CACHE")
    curves = json.load(open(cache)) if cache and os.path.exists(cache) else {}
    for name, prob in probs.items():
        curve = curves.get(name) or scipy_curve(name, prob, refs[name])
        curves[name] = curve
        for p in (q for q in ours if q["problem"] == name):
            row = {"problem": name, "rtol": p["rtol"], "error": p["error"]}
            for key in ("evaluations", "jacobians", "factorizations"):
                theirs = at_error(curve, p["error"], key)
                row[key] = p[key]
                row["scipy_" + key] = theirs
                row[key + "_ratio"] = (p[key] / theirs) if theirs else None
            rows.append(row)
    if cache:
        json.dump(curves, open(cache, "w"))
    if "--json" in sys.argv:
        print(json.dumps(rows, indent=2))
        return
    print("radau5 (softstep) vs SciPy Radau at the same achieved error (ratio < 1: softstep needs less)")
    print(f"{'problem':<17} {'rtol':>7} {'error':>9} | {'f evals':>7} {'scipy':>8} {'ratio':>5} | "
          f"{'jacs':>5} {'scipy':>7} | {'LUs':>5} {'scipy':>7} {'ratio':>5}")
    fmt = lambda v, w, d=0: f"{v:>{w}.{d}f}" if v is not None else f"{'-':>{w}}"
    for r in rows:
        print(f"{r['problem']:<17} {r['rtol']:>7.0e} {r['error']:>9.2e} | {r['evaluations']:>7} "
              f"{fmt(r['scipy_evaluations'], 8)} {fmt(r['evaluations_ratio'], 5, 2)} | {r['jacobians']:>5} "
              f"{fmt(r['scipy_jacobians'], 7)} | {r['factorizations']:>5} {fmt(r['scipy_factorizations'], 7)} "
              f"{fmt(r['factorizations_ratio'], 5, 2)}")


if __name__ == "__main__":
    main()
