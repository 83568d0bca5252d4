"""The laboratory from Python gives the CLI's answers: diagnose, convergence and stability are
the engine's softstep::lab functions with the CLI's --json fields."""

import json

import pytest

import softstep
from softstep import Scene, SceneError


def test_diagnose_is_softstep_diagnose(cli):
    d = softstep.diagnose(Scene.preset("gona-blow"), "euler", 0.01, 30.0)
    assert d == json.loads(cli("diagnose", "gona-blow", "--integrator", "euler", "--dt", "0.01", "--duration", "30", "--json"))
    assert d["verdict"] == "numerical-instability" and d["largest_stable_step"] < 0.01


def test_stability_is_softstep_stability(cli):
    assert softstep.stability("rk4") == json.loads(cli("stability", "--integrator", "rk4", "--json"))
    limits = {l["problem"]: l for l in softstep.stability("implicit-euler")["limits"]}
    assert limits["real-axis"]["measured"] is None, "A-stable: unbounded"


def test_convergence_is_softstep_convergence(cli):
    c = softstep.convergence(Scene.preset("pendulum"), "midpoint")
    assert c == json.loads(cli("convergence", "pendulum", "--integrator", "midpoint", "--json"))
    assert abs(c["measured_order"] - 2) < 0.2


def test_bad_lab_arguments_are_scene_errors():
    with pytest.raises(SceneError) as e:
        softstep.diagnose(Scene.preset("box-good"), "euler", -0.01, 1.0)
    assert e.value.path == "dt"
    with pytest.raises(SceneError) as e:
        softstep.convergence(Scene.preset("pendulum"), "rk4", steps=[0.01])
    assert e.value.path == "steps"


def test_the_catalogues_list_every_preset_and_integrator():
    assert ("box-good" in dict(softstep.presets())) and len(softstep.integrators()) >= 15
