"""Every System method against the command line's JSON on the shipped specs (1e-12)."""

import json
import re

import numpy as np
import pytest

import nhpid
from conftest import ROOT, assert_close, cli_json, run_cli, spec

# Every shipped spec, with a run long enough to leave the initial state (3 s; the unicycle's
# whole 30 s run).
SPECS = sorted(
    str(p.relative_to(ROOT / "specs"))
    for p in (ROOT / "specs").rglob("*.nhpid")
    # Deriving these two models takes longer than all the others together; the other trailers
    # and SE2 tracking specs take the same paths.
    if p.name not in ("ntrailer_12.nhpid", "unicycle_se2_eight.nhpid")
)


def t_end_of(name):
    return 30 if name == "unicycle.nhpid" else 3


@pytest.mark.parametrize("name", SPECS)
def test_simulate_is_the_clis_json_and_the_methods_are_its_numbers(name, tmp_path):
    s = nhpid.load(spec(name))
    t_end = t_end_of(name)
    want, report = cli_json("simulate", spec(name), "--t-end", t_end, tmp_path=tmp_path, stdout=True)
    run = s.simulate(t_end=t_end)
    got = json.loads(run.to_json())
    assert_close(got, want)
    # The arrays are the JSON's numbers.
    samples = want["samples"]
    assert run.t.shape == (len(samples),)
    assert run.q.shape == (len(samples), len(s.q_names))
    assert run.v.shape == run.z.shape == run.control.shape == (len(samples), len(s.v_names))
    assert want["frame"] == s.v_names == run.v_names
    for k, sample in enumerate(samples):
        assert_close(run.t[k], sample["t"])
        assert_close(list(run.v[k]), sample["v"])
        assert_close(list(run.z[k]), sample["z"])
        assert_close(list(run.control[k]), sample["control"])
        assert_close(run.V[k], sample["V"])
        assert_close(run.kinetic_energy[k], sample["kinetic_energy"])
        assert_close(run.total_energy[k], sample["total_energy"])
        assert_close(run.constraint_residual[k], sample["constraint_residual"])
        if "inputs" in sample:
            assert_close(list(run.inputs[k]), sample["inputs"])
    # The System's methods give the run's numbers at its states.
    tracking = "reference" in samples[0]
    for k in range(0, len(samples), 20):
        q, v, z, t = run.q[k], run.v[k], run.z[k], run.t[k]
        assert_close(list(s.control(q, v, z, t=t)), samples[k]["control"])
        if not tracking:
            assert_close(s.morse(q), samples[k]["V"])
        if s.input_names:
            assert_close(list(s.actuators(q, v, z, t=t)), samples[k]["inputs"])
    # The rest point is the one the command line's report names.
    if not tracking:
        # A run still moving at its end names the D-critical point nearest to where it is.
        line = re.search(r"(?:comes to rest|where it is now): (.*)", report).group(1)
        assert run.rest["text"] == line


def test_layout_and_initial_state_are_the_specs():
    s = nhpid.load(spec("spherical_robot.nhpid"))
    assert s.q_names == [f"Q_{i}{j}" for i in range(3) for j in range(3)] + ["x", "y"]
    assert s.v_names == ["w0", "w1", "w2", "dx", "dy"]
    assert s.v_frames[:3] == ["body velocity of Q (SO3)"] * 3
    assert s.v_frames[3:] == ["coordinate rate of x", "coordinate rate of y"]
    assert s.params == {"J0": 0.02, "J1": 0.025, "J2": 0.03, "m": 1.5, "r": 0.1, "kx": 1.0}
    assert s.gains == {"kp": 4.0, "kd": 2.0, "ki": 0.3}
    q, v, z = s.initial_state()
    R = q[:9].reshape(3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert (q[9], q[10]) == (0.6, -0.4)
    assert not v.any() and not z.any()
    d = nhpid.load(spec("diffdrive.nhpid"), set={"kp": 10, "x": 0.5, "b": "0.25"})
    assert d.input_names == ["tau_r", "tau_l"]
    assert d.gains["kp"] == 10 and d.params["b"] == 0.25
    assert d.initial_state()[0][0] == 0.5


def test_sampled_and_open_loop_runs_are_the_clis(tmp_path):
    path = spec("diffdrive.nhpid")
    s = nhpid.load(path, set={"kd": 3})
    want = cli_json(
        "simulate", path, "--set", "kd=3", "--sample-rate", 100, "--saturate", "tau_r=1.5",
        "--t-end", 10, tmp_path=tmp_path,
    )
    got = s.simulate(sample_rate=100, limit={"tau_r": 1.5}, t_end=10)
    assert_close(json.loads(got.to_json()), want)
    want = cli_json(
        "simulate", path, "--open-loop", "--input", "tau_r=0.1", "--t-end", 2,
        "--at", "0:0.5:2", tmp_path=tmp_path,
    )
    got = s.simulate(open_loop=True, inputs={"tau_r": 0.1}, t_end=2, at=["0:0.5:2"])
    assert_close(json.loads(got.to_json()), want)
    assert got.rest is not None and got.W is None


def test_lyapunov_and_disturbance_are_the_clis(tmp_path):
    path = spec("unicycle.nhpid")
    want = cli_json(
        "simulate", path, "--lyapunov", "1,2,3,4", "--disturbance", "dx=0.1", "--t-end", 5,
        "--method", "rk4", "--dt", "0.002", tmp_path=tmp_path,
    )
    got = nhpid.load(path).simulate(
        lyapunov=(1, 2, 3, 4), disturbance={"dx": 0.1}, t_end=5, method="rk4", dt=0.002
    )
    assert_close(json.loads(got.to_json()), want)
    assert_close(list(got.W), [x["W"] for x in want["samples"]])


def test_plant_is_the_open_loop_run():
    """`plant` with the held commands is the open-loop run's acceleration (finite difference)."""
    s = nhpid.load(spec("diffdrive.nhpid"))
    run = s.simulate(open_loop=True, inputs={"tau_r": 0.2, "tau_l": 0.1}, t_end=1,
                     at=[0, 1e-4], method="rk4", dt=1e-5)
    a = s.plant(run.q[0], run.v[0], [0.2, 0.1])
    np.testing.assert_allclose((run.v[1] - run.v[0]) / 1e-4, a, rtol=1e-3)
    u = nhpid.load(spec("unicycle.nhpid"))
    q, v, _ = u.initial_state()
    # Without inputs the command is the force covector itself: the constrained plant under
    # γ moves along the heading only.
    np.testing.assert_allclose(u.plant(q, v, [1.0, 0, 0]), [np.cos(0.6) ** 2, np.cos(0.6) * np.sin(0.6), 0],
                               atol=1e-14)


@pytest.mark.parametrize("name", ["unicycle.nhpid", "diffdrive.nhpid"])
def test_certify_critical_sweep_are_the_clis_json(name, tmp_path):
    path = spec(name)
    s = nhpid.load(path, set={"kp": 15})
    flags = ["--samples", 40, "--direct-samples", 40, "--runs", 1, "--t-end", 2, "--box", "x=-1:1"]
    done = run_cli("certify", path, "--set", "kp=15", *flags, "--json", check=False)
    want = json.loads(done.stdout)
    got = s.certify(samples=40, direct_samples=40, runs=1, t_end=2, box={"x": (-1, 1)})
    assert_close(dict(got), want)
    assert got.exit_code == done.returncode
    assert got.verdict == want["verdict"] and got.verdict in ("certified", "violation", "not_applicable")
    assert got.meaning.startswith(got.verdict.replace("_", " "))

    done = run_cli("critical", path, "--set", "kp=15", "--starts", 16, "--seed", 3, "--json")
    got = s.critical(starts=16, seed=3)
    assert_close(dict(got), json.loads(done.stdout))
    assert got.exit_code == 0

    want = cli_json("sweep", path, "--set", "kp=15", "--samples", 8, "--t-end", 4,
                    "--gain-box", "kd=1:3", "--threads", 2, tmp_path=tmp_path)
    got = s.sweep(8, t_end=4, gain_box={"kd": (1, 3)}, threads=2)
    assert_close(dict(got), want)


def test_generate_is_the_clis_output():
    for flags, kwargs in [([], {}), (["--controller"], {"controller": True}),
                          (["--controller", "--float", "f32"], {"controller": True, "float": "f32"})]:
        want = run_cli("generate", "specs/diffdrive.nhpid", *flags).stdout
        assert nhpid.generate(spec("diffdrive.nhpid"), **kwargs) == want
    text = (ROOT / "specs" / "unicycle.nhpid").read_text()
    assert "pub mod" in nhpid.generate(text)
