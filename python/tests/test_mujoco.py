"""The MuJoCo example run headless: the robot comes to rest on nhpid's D-critical line, as
nhpid's own sampled run does, without its wheels slipping."""

import importlib.util

import numpy as np

from conftest import ROOT

EXAMPLE = ROOT / "examples" / "python" / "mujoco_diffdrive.py"

# Measured: the largest body-frame lateral velocity of the run is 2.4e-3 m/s (in the first
# second, at wheel forces up to a third of μN) and the largest wheel slip speed 1.3e-3 m/s,
# against forward speeds up to 0.3 m/s; a slipping wheel shows as 1e-1 m/s and more.
LATERAL_SLIP_BOUND = 5e-3
WHEEL_SLIP_BOUND = 5e-3


def load_example():
    spec = importlib.util.spec_from_file_location("mujoco_diffdrive", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_mujoco_robot_comes_to_rest_on_the_d_critical_line(tmp_path):
    ex = load_example()
    model = ex.build_model()
    s, p = ex.matched_system(model)
    # The matched parameters are the compiled model's: 4.5 kg, the wheels' spin inertia added.
    assert abs(p["mass"] - 4.5) < 1e-12
    assert abs(p["m"] - (p["mass"] + 2 * p["wheel_spin_inertia"] / ex.RADIUS**2)) < 1e-12
    assert s.params["m"] == p["m"] and s.params["J"] == p["J"]
    run = s.simulate(sample_rate=ex.RATE, t_end=ex.T_END)
    assert ex.friction_demand(run, p) < 0.5, "the gains keep each wheel inside its friction cone"
    mj = ex.run_mujoco(s, model)
    assert abs(mj["t"][-1] - 30) < 1e-9
    q, v = mj["q"][-1], mj["v"][-1]
    assert abs(q[0]) < 5e-3 and abs(np.sin(q[2])) < 5e-3, q
    assert np.linalg.norm(v) < 1e-3, v
    # Where on the line: nhpid's prediction.
    assert abs(q[1] - run.q[-1][1]) < 1e-3
    assert np.abs(mj["lateral"]).max() < LATERAL_SLIP_BOUND
    assert mj["slip"].max() < WHEEL_SLIP_BOUND
    assert ex.plot(mj, run, tmp_path / "plot.png").exists()
