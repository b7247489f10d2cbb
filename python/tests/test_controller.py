"""`ctl.update` against the generated standalone controller on random states (1e-12): the
vectors are written by the Rust test `tests/codegen/python_controller_vectors.rs`."""

import json
import os
import pathlib

import numpy as np
import pytest

import nhpid
from conftest import TARGET, spec

VECTORS = pathlib.Path(
    os.environ.get("NHPID_CONTROLLER_VECTORS", TARGET / "tmp" / "python" / "controller_vectors.json")
)


def vectors():
    if not VECTORS.exists():
        pytest.fail(
            f"{VECTORS} is missing: run `cargo test --test codegen python_controller_vectors` first "
            "(it writes the generated controllers' outputs)"
        )
    return json.loads(VECTORS.read_text())


def test_update_is_the_generated_controllers_output():
    doc = vectors()
    assert set(doc) == {"specs/unicycle.nhpid", "specs/diffdrive.nhpid", "specs/spherical_robot.nhpid"}
    compared = 0
    for name, runs in doc.items():
        s = nhpid.load(spec(name.removeprefix("specs/")))
        for run in runs:
            ctl = s.controller(z_limit=run["z_limit"])
            for step in run["steps"]:
                if step["set_kp"] is not None:
                    ctl.set_param("kp", step["set_kp"])
                gamma, u = ctl.update(np.array(step["q"]), step["v"], step["dt"])
                scale = max(1.0, np.abs(step["gamma"]).max())
                np.testing.assert_allclose(gamma, step["gamma"], rtol=0, atol=1e-12 * scale)
                np.testing.assert_allclose(u, step["u"], rtol=0, atol=1e-12 * max(1.0, np.abs(step["u"] or [0]).max()))
                np.testing.assert_allclose(ctl.z, step["z"], rtol=0, atol=1e-12)
                compared += 1
    assert compared == 3 * 2 * 40


def test_reset_z_and_params():
    s = nhpid.load(spec("diffdrive.nhpid"))
    ctl = s.controller()
    q, v, _ = s.initial_state()
    g1, u1 = ctl.update(q, v, 0.01)
    assert u1.shape == (2,) and g1.shape == (3,)
    assert ctl.z.any()
    ctl.reset()
    assert not ctl.z.any()
    g2, u2 = ctl.update(q, v, 0.01)
    np.testing.assert_array_equal(g1, g2)
    ctl.z = [0.1, 0.2, 0.3]
    np.testing.assert_array_equal(ctl.z, [0.1, 0.2, 0.3])
    ctl.set_param("kp", 5.0)
    assert ctl.params["kp"] == 5.0 and s.gains["kp"] == 20.0, "the System keeps its values"
    assert ctl.z_limit is None
    ctl.z_limit = 0.01
    ctl.update(q, v, 0.01)
    assert np.linalg.norm(ctl.z) <= 0.01 + 1e-15  # the metric is the identity here


def test_a_loop_of_updates_is_the_sampled_run():
    """Driving the plant by hand (zero-order hold, RK4 steps of `plant`) with ctl.update gives
    the sampled-data run of `simulate(sample_rate=...)`."""
    s = nhpid.load(spec("diffdrive.nhpid"))
    run = s.simulate(sample_rate=50, t_end=2, at=[0, 1, 2], method="rk4", dt=1e-3)
    ctl = s.controller()
    q, v, _ = s.initial_state()
    h, steps = 0.02, 20
    for k in range(100):
        _, u = ctl.update(q, v, h)
        for _ in range(steps):
            q, v = rk4(s, q, v, u, h / steps)
    np.testing.assert_allclose(q, run.q[-1], atol=1e-9)
    np.testing.assert_allclose(v, run.v[-1], atol=1e-9)


def rk4(s, q, v, u, dt):
    def f(q, v):
        return s.q_dot(q, v), s.plant(q, v, u)

    k1 = f(q, v)
    k2 = f(q + dt / 2 * k1[0], v + dt / 2 * k1[1])
    k3 = f(q + dt / 2 * k2[0], v + dt / 2 * k2[1])
    k4 = f(q + dt * k3[0], v + dt * k3[1])
    return (q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))


def test_the_benchmark_hook_runs_and_restores_z():
    s = nhpid.load(spec("unicycle.nhpid"))
    ctl = s.controller()
    q, v, _ = s.initial_state()
    ctl.update(q, v, 0.01)
    z = ctl.z.copy()
    assert ctl._time_rust_updates(q, v, 0.01, 10) > 0
    np.testing.assert_array_equal(ctl.z, z)
