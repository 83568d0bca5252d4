"""The stability-map notebook runs end to end (nbclient) and writes its figure, and the map's
predictor is the measurement's: RK4's measured largest stable step on box-good lies within 10%
below its linear line at stiff springs."""

import os
from pathlib import Path

import pytest

import softstep
from softstep import figures

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "stability-map.ipynb"


def test_the_stability_map_notebook_runs_and_draws_its_figure(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    out = tmp_path / "map.png"
    os.environ["STABILITY_MAP_OUT"] = str(out)
    try:
        nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    finally:
        del os.environ["STABILITY_MAP_OUT"]
    assert out.stat().st_size > 10_000
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "numerical-instability" in printed and "predicted" in printed


def test_the_predictor_meets_the_measured_limit_of_rk4():
    scene = softstep.Scene.preset("box-good")
    t = softstep.sweep(figures.stability_map_spec(scene, ["rk4", "euler"], stiffness=(100, 1000, 2)))
    for r in t.rows():
        line = figures.predicted_limit(scene, r["integrator"], [r["springs.stiffness"]])
        if r["integrator"] == "euler":
            assert line is None, "explicit Euler has no imaginary-axis limit"
        else:
            assert 0.9 * line[0] < r["largest_stable_step"] < 1.1 * line[0]


def test_the_highest_frequency_of_one_spring_is_sqrt_of_2k_over_m():
    # Two free 1 kg particles on a spring: the relative mode has omega^2 = 2k/m.
    s = softstep.Scene.from_dict({"format": "softstep-scene/1", "name": "two",
                                  "particles": [{"position": [0, 0, 0]}, {"position": [1, 0, 0]}],
                                  "springs": [{"a": 0, "b": 1, "stiffness": 50, "damping": 0}]})
    assert abs(figures.highest_frequency(s) - 10.0) < 1e-9
