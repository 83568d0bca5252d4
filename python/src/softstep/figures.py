"""The stability map: for a scene, the largest stable step of each method against spring
stiffness (log-log) — measured by a diagnosis sweep (the column's "halve the step" test, then
bisection) — with the linear predictor's line where the method has one.

The predictor: at rest, the scene's springs are a linear system ``M x'' = -K x`` whose fastest
mode has ``omega_max = sqrt(lambda_max(M^-1 K))``; a method whose stability region reaches the
imaginary axis up to ``h omega < c`` (RK4 2.83, symplectic Euler and Verlet 2: ``softstep
stability``'s undamped limit) is predicted stable for ``h < c / omega_max``. ``K`` is linear in
the stiffness, so the line has slope -1/2. Methods with no such limit (explicit Euler, midpoint:
c = 0, saved only by damping; the implicit ones: unbounded) get no line.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, Optional, Sequence

import numpy as np

from . import _softstep
from ._softstep import Scene


def highest_frequency(scene: Scene, stiffness: Optional[float] = None) -> float:
    """``omega_max`` (rad/s) of the scene's springs linearised at their rest lengths (every
    spring of stiffness ``stiffness`` N/m when given); pinned particles held."""
    d = scene.to_dict()
    x = np.array([p["position"] for p in d["particles"]], dtype=float)
    m = np.array([p.get("mass", 1.0) for p in d["particles"]], dtype=float)
    free = np.array([not p.get("pinned", False) for p in d["particles"]])
    n = len(x)
    k = np.zeros((3 * n, 3 * n))
    for s in d["springs"]:
        a, b = s["a"], s["b"]
        u = x[b] - x[a]
        length = np.linalg.norm(u)
        if length == 0:
            continue
        u /= length
        block = (stiffness if stiffness is not None else s["stiffness"]) * np.outer(u, u)
        for i, j, sign in [(a, a, 1), (b, b, 1), (a, b, -1), (b, a, -1)]:
            k[3 * i:3 * i + 3, 3 * j:3 * j + 3] += sign * block
    keep = np.repeat(free, 3)
    w = 1.0 / np.sqrt(np.repeat(m, 3)[keep])
    sym = w[:, None] * k[np.ix_(keep, keep)] * w[None, :]
    if sym.size == 0:
        return 0.0
    return float(np.sqrt(max(np.linalg.eigvalsh(sym)[-1], 0.0)))


def stability_map_spec(
    scene: Any,
    integrators: Sequence[str] = ("euler", "midpoint", "rk4", "symplectic-euler", "verlet"),
    stiffness: Sequence[float] = (1.0, 1000.0, 10),
    dt: float = 0.5,
    duration: float = 10.0,
) -> Dict[str, Any]:
    """The diagnosis sweep behind the map: every spring's stiffness over a logspace ``(from,
    to, count)``, each method diagnosed from a step of ``dt`` (large: it must explode for the
    diagnosis to bisect for the largest stable step), trials of ``duration`` s."""
    a, b, count = stiffness
    return {
        "format": "softstep-sweep/1",
        "scenes": [scene],
        "integrators": list(integrators),
        "steps": [dt],
        "duration": duration,
        "mode": "diagnose",
        "overrides": {"springs.stiffness": {"logspace": [a, b, int(count)]}},
    }


def predicted_limit(scene: Scene, method: str, stiffness: Iterable[float]) -> Optional[np.ndarray]:
    """The predictor's largest stable step (s) for each stiffness, or None when ``method`` has
    no finite imaginary-axis limit."""
    undamped = {lim["problem"]: lim for lim in _softstep.stability(method)["limits"]}["undamped"]
    # Theory 0 (explicit Euler, midpoint, Heun): the bisection's small positive number is only
    # how slowly 5000 steps grow, not a limit; None (unbounded): A-stable.
    c = undamped["measured"]
    if c is None or undamped["theory"] == 0:
        return None
    ks = np.asarray(list(stiffness), dtype=float)
    omega1 = highest_frequency(scene, 1.0)
    return c / (omega1 * np.sqrt(ks))


def stability_map(table, scene: Scene, ax=None):
    """Draws the map from a diagnosis sweep's table (see :func:`stability_map_spec`): measured
    largest stable steps as points (a method stable at the sweep's step is drawn at that step,
    hollow: "at least"), the predictor's lines dashed. Returns the matplotlib axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(10, 5))
    rows = list(table.rows())
    methods = list(dict.fromkeys(r["integrator"] for r in rows))
    for i, method in enumerate(methods):
        mine = sorted((r for r in rows if r["integrator"] == method), key=lambda r: r["springs.stiffness"])
        colour = f"C{i}"
        ks = np.array([r["springs.stiffness"] for r in mine])
        found = [(r["springs.stiffness"], r["largest_stable_step"]) for r in mine if r["largest_stable_step"]]
        if found:
            fk, fh = zip(*found)
            ax.loglog(fk, fh, "o-", color=colour, label=f"{method} (measured)")
        held = [(r["springs.stiffness"], r["dt"]) for r in mine if r["verdict"] == "stable"]
        if held:
            hk, hh = zip(*held)
            ax.loglog(hk, hh, "o", mfc="none", color=colour, label=f"{method} stable at the largest step tried")
        line = predicted_limit(scene, method, ks)
        if line is not None:
            ax.loglog(ks, line, "--", color=colour, label=f"{method} (predictor)")
    ax.set_xlabel("spring stiffness ks (N/m)")
    ax.set_ylabel("largest stable step (s)")
    ax.set_title(f"Stability map: {scene.name}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.02, 1))
    return ax
