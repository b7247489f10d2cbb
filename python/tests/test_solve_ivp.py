"""scipy's solve_ivp on `s.rhs` (with `s.q_dot`) against `s.simulate` (1e-8)."""

import numpy as np
from scipy.integrate import solve_ivp

import nhpid
from conftest import spec


def field(s):
    nq, n = len(s.q_names), len(s.v_names)

    def f(t, x):
        q, v, z = x[:nq], x[nq:nq + n], x[nq + n:]
        v_dot, z_dot = s.rhs(q, v, z, t)
        return np.concatenate([s.q_dot(q, v), v_dot, z_dot])

    return f


def test_solve_ivp_on_rhs_is_simulate():
    s = nhpid.load(spec("unicycle.nhpid"))
    times = np.linspace(0, 10, 11)
    run = s.simulate(t_end=10, at=list(times), rtol=1e-12, atol=1e-14)
    x0 = np.concatenate(s.initial_state())
    sol = solve_ivp(field(s), (0, 10), x0, method="DOP853", t_eval=times, rtol=1e-12, atol=1e-14)
    assert sol.success
    nq, n = len(s.q_names), len(s.v_names)
    np.testing.assert_allclose(sol.y[:nq].T, run.q, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sol.y[nq:nq + n].T, run.v, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sol.y[nq + n:].T, run.z, rtol=0, atol=1e-8)
