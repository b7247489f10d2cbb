"""Errors raise, with the command line's text: spec errors at the right line and column, bad
`set` values, bad keyword arguments, and inputs that are not finite (never a NaN result)."""

import math
import re

import numpy as np
import pytest

import nhpid
from conftest import ROOT, run_cli, spec

UNICYCLE = (ROOT / "specs" / "unicycle.nhpid").read_text()


def located(message):
    """(line, column) of the first `--> file:LINE:COLUMN` of a rendered diagnostic."""
    m = re.search(r"--> .*:(\d+):(\d+)", message)
    return int(m.group(1)), int(m.group(2))


@pytest.mark.parametrize(
    "broken, line, column, code",
    [
        # An unknown name, on the constraint's line, at the name.
        (UNICYCLE.replace("sin(theta) * dx", "sin(thetta) * dx"), 6, 20, "E0003"),
        # A syntax error: a missing semicolon, reported where the next item starts.
        (UNICYCLE.replace("param m = 1, J = 1;", "param m = 1, J = 1"), None, None, None),
        # A non-ASCII character before the error counts as one column.
        (UNICYCLE.replace("system Unicycle {", "system Unicycle { // é").replace("morse 0.5", "morse é + 0.5"),
         7, 11, None),
    ],
)
def test_spec_errors_raise_with_line_column_and_code(broken, line, column, code, tmp_path):
    with pytest.raises(nhpid.SpecError) as info:
        nhpid.load(broken)
    e = info.value
    assert (e.line, e.column) == located(str(e)), "the attributes are where the diagnostic points"
    if line is not None:
        assert (e.line, e.column) == (line, column)
    if code is not None:
        assert e.code == code
    assert re.fullmatch(r"E\d{4}", e.code)
    assert str(e).startswith(f"error[{e.code}]")
    # The message is the command line's diagnostic, byte for byte (but the file name).
    path = tmp_path / "bad.nhpid"
    path.write_text(broken)
    with pytest.raises(nhpid.SpecError) as from_file:
        nhpid.load(str(path))
    done = run_cli("check", path, check=False)
    assert done.returncode != 0
    assert str(from_file.value) == done.stderr.strip()
    assert isinstance(e, nhpid.Error)


def test_bad_set_values_raise_value_error_with_the_clis_text(monkeypatch):
    monkeypatch.chdir(ROOT)  # the same label in the diagnostics as the command line's
    cases = [
        ({"kpp": 1}, "kpp=1"),  # unknown name, with a suggestion
        ({"kp": -1}, "kp=-1"),  # outside the gain rule
        ({"m": 0}, "m=0"),  # the metric is no longer positive definite
        ({"x": "rotvec(1, 2, 3)"}, "x=rotvec(1, 2, 3)"),
    ]
    for sets, flag in cases:
        with pytest.raises(ValueError) as info:
            nhpid.load("specs/unicycle.nhpid", set=sets)
        done = run_cli("certify", "specs/unicycle.nhpid", "--set", flag, check=False)
        assert done.returncode != 0
        assert str(info.value) in done.stderr, (str(info.value), done.stderr)
    with pytest.raises(ValueError, match="finite"):
        nhpid.load(spec("unicycle.nhpid"), set={"kp": math.nan})


def test_bad_keyword_arguments_raise():
    s = nhpid.load(spec("unicycle.nhpid"))
    with pytest.raises(TypeError, match="unexpected keyword argument 't_final'"):
        s.simulate(t_final=3)
    with pytest.raises(TypeError, match="unexpected keyword argument 'json'"):
        s.certify(json=True)
    with pytest.raises(ValueError, match="must be a positive number"):
        s.simulate(t_end=-1)
    with pytest.raises(ValueError, match="must be finite"):
        s.simulate(t_end=math.inf)
    with pytest.raises(ValueError, match="must be finite"):
        s.simulate(rtol=math.nan)
    with pytest.raises(ValueError, match="add --sample-rate"):
        s.simulate(limit={"dx": 1})
    with pytest.raises(ValueError, match="--radius"):
        s.certify(radius=math.nan)
    with pytest.raises(ValueError, match="bounds must be finite"):
        s.critical(box={"x": (0, math.inf)})
    with pytest.raises(ValueError, match="invalid value"):
        s.simulate(method="euler")
    with pytest.raises(ValueError, match="unknown route"):
        nhpid.load(spec("unicycle.nhpid"), route="fast")


def test_inputs_that_are_not_finite_raise():
    s = nhpid.load(spec("diffdrive.nhpid"))
    q, v, z = s.initial_state()
    bad = q.copy()
    bad[2] = math.nan
    for call in (
        lambda: s.rhs(bad, v, z),
        lambda: s.rhs(q, np.array([0, math.inf, 0]), z),
        lambda: s.control(q, v, [0, 0, math.nan]),
        lambda: s.morse(bad),
        lambda: s.plant(q, v, [math.nan, 0]),
        lambda: s.q_dot(bad, v),
    ):
        with pytest.raises(ValueError, match="finite"):
            call()
    with pytest.raises(ValueError, match="2 entries; the system has 3"):
        s.rhs(q[:2], v, z)
    ctl = s.controller()
    for args in ((bad, v, 0.01), (q, [math.inf, 0, 0], 0.01), (q, v, 0.0), (q, v, math.nan)):
        with pytest.raises(nhpid.ControlError, match="invalid input"):
            ctl.update(*args)
    assert not ctl.z.any(), "a failed update leaves z unchanged"
    with pytest.raises(nhpid.ControlError):
        ctl.set_param("kp", math.nan)
    with pytest.raises(nhpid.ControlError, match="unknown parameter"):
        ctl.set_param("kq", 1.0)
    # A configuration far outside the model's domain gives an error, not a NaN.
    with pytest.raises(nhpid.SimulationError):
        s.control([0, 0, 1e308], [1e308, 1e308, 0], [0, 0, 0])


def test_simulate_raises_value_error_for_arguments_that_do_not_describe_a_run():
    s = nhpid.load(spec("unicycle.nhpid"))
    cases = [
        # A name that says "failed" is still a bad argument (the kind decides, not the text).
        ({"disturbance": {"failed": 1.0}}, "unknown frame velocity `failed`"),
        ({"lyapunov": (1, 2, 3)}, "takes four numbers"),
        ({"open_loop": True, "sample_rate": 100}, "cannot be combined with --sample-rate"),
        ({"inputs": {"tau": 1.0}}, "add --open-loop"),
    ]
    for kwargs, text in cases:
        with pytest.raises(ValueError, match=re.escape(text)) as info:
            s.simulate(**kwargs)
        assert not isinstance(info.value, nhpid.SimulationError)


def test_simulate_raises_simulation_error_for_a_run_that_failed(monkeypatch):
    monkeypatch.chdir(ROOT)
    # The integration meets a value that is not finite: the command's "simulation failed".
    s = nhpid.load("specs/unicycle.nhpid", set={"x": 1e200})
    with pytest.raises(nhpid.SimulationError, match="the simulation failed") as info:
        s.simulate(t_end=1)
    done = run_cli("simulate", "specs/unicycle.nhpid", "--set", "x=1e200", "--t-end", "1",
                   check=False)
    assert done.returncode == 1
    assert str(info.value) == done.stderr.strip()
    # The run went through but left the constraint distribution (a step far too long).
    with pytest.raises(nhpid.SimulationError, match="left the constraint distribution"):
        nhpid.load(spec("unicycle.nhpid")).simulate(method="rk4", dt=0.9, t_end=5)
