"""nhpid's differential-drive controller on a MuJoCo robot.

An MJCF robot — a chassis on two wheels on hinge joints with torque motors, and two frictionless
ball casters front and back (their
``priority`` makes their frictionless ``condim="1"`` win over the floor's friction) — is driven at 100 Hz by ``s.controller()`` with a zero-order hold
(MuJoCo steps at 1 ms in between), from the spec's initial condition for 30 s, and plotted next
to nhpid's own sampled-data run ``s.simulate(sample_rate=100)`` of the same spec.

What is matched, from MuJoCo's compiled model (``matched_parameters``):

- the mass ``m``: the robot's total mass, plus ``2 I_w / r²`` — the unicycle model has no wheels,
  but each wheel spins at ``(v ± b ω) / r`` as the robot rolls, so its spin inertia ``I_w`` about
  the axle adds ``I_w / r²`` to the mass (and ``I_w b² / r²`` to the yaw inertia) that the
  torques must accelerate;
- the yaw inertia ``J``: the robot's inertia about the vertical axis through the axle midpoint
  (every body's inertia moved there), plus ``2 I_w b² / r²``;
- the wheel radius ``r`` and half the track ``b`` are the MJCF's. The chassis and the casters are
  symmetric about the axle, so the centre of mass is on it, as the unicycle model assumes.

What the unicycle model cannot see: contact softness and slip (MuJoCo's friction is a soft
constraint; the robot creeps sideways a little where the model has the constraint exactly), the
casters' small contact forces, and pitching of the chassis under the wheel torques.

Friction and gains: the wheels do not slip while the force each wheel needs, ``|τ| / r`` along
the heading together with its share of the lateral constraint force, stays inside its friction
cone ``μ N``. The spec's gains ``kp = 20, kd = 2, ki = 0.5`` are for a 1 kg robot; for this
4.5 kg robot ``kp = 4, kd = 1.5, ki = 1`` keep the peak wheel force to about a third of ``μ N``
at ``μ = 1`` (rubber on a hard floor), which ``friction_demand`` computes from nhpid's run before
MuJoCo is involved (``python mujoco_diffdrive.py`` prints it), and the run then comes to rest on
nhpid's D-critical line ``x = 0, θ = 0`` well inside 30 s. The measured lateral slip (body-frame
lateral velocity) is printed and asserted in ``python/tests/test_mujoco.py``.

Run: ``python examples/python/mujoco_diffdrive.py [--plot out/mujoco_diffdrive.png]``
(headless: matplotlib's Agg backend is used when no display is set).
"""

import argparse
import os
import pathlib
import sys

import mujoco
import numpy as np

import nhpid

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "diffdrive.nhpid"

RADIUS = 0.1  # wheel radius r
HALF_TRACK = 0.2  # half the distance between the wheels, b
MU = 1.0  # wheel-floor friction coefficient
GAINS = {"kp": 4.0, "kd": 1.5, "ki": 1.0}
RATE = 100.0  # controller rate, Hz
T_END = 30.0

MJCF = f"""
<mujoco model="diffdrive">
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default>
    <geom solref="0.004 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1" friction="{MU} 0.005 0.0001"/>
    <body name="chassis" pos="0 0 {RADIUS}">
      <freejoint name="root"/>
      <geom name="body" type="box" size="0.15 0.08 0.03" mass="4" contype="0" conaffinity="0"/>
      <geom name="caster_front" type="sphere" size="0.02" pos="0.13 0 {-(RADIUS - 0.02)}"
            mass="0.05" condim="1" priority="1" friction="0 0 0"/>
      <geom name="caster_back" type="sphere" size="0.02" pos="-0.13 0 {-(RADIUS - 0.02)}"
            mass="0.05" condim="1" priority="1" friction="0 0 0"/>
      <body name="wheel_right" pos="0 {-HALF_TRACK} 0">
        <joint name="right" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="{RADIUS}" mass="0.2" friction="{MU} 0.005 0.0001"/>
      </body>
      <body name="wheel_left" pos="0 {HALF_TRACK} 0">
        <joint name="left" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="{RADIUS}" mass="0.2" friction="{MU} 0.005 0.0001"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau_r" joint="right"/>
    <motor name="tau_l" joint="left"/>
  </actuator>
</mujoco>
"""


def build_model():
    return mujoco.MjModel.from_xml_string(MJCF)


def matched_parameters(model):
    """The spec's m, J, r, b from MuJoCo's compiled model (module docstring)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chassis = model.body("chassis").id
    centre = data.xpos[chassis]
    mass = float(model.body_subtreemass[chassis])
    yaw = 0.0
    for b in range(1, model.nbody):
        R = data.ximat[b].reshape(3, 3)
        inertia = R @ np.diag(model.body_inertia[b]) @ R.T
        d = data.xipos[b] - centre
        yaw += inertia[2, 2] + model.body_mass[b] * (d[0] ** 2 + d[1] ** 2)
    wheel = model.body("wheel_right").id
    axle = np.array([0.0, 1.0, 0.0])
    R = data.ximat[wheel].reshape(3, 3)
    spin = float(axle @ (R @ np.diag(model.body_inertia[wheel]) @ R.T) @ axle)
    r, b = RADIUS, HALF_TRACK
    return {
        "m": mass + 2 * spin / r**2,
        "J": yaw + 2 * spin * b**2 / r**2,
        "r": r,
        "b": b,
        "mass": mass,
        "yaw_inertia": yaw,
        "wheel_spin_inertia": spin,
    }


def matched_system(model):
    p = matched_parameters(model)
    sets = {k: p[k] for k in ("m", "J", "r", "b")}
    return nhpid.load(str(SPEC), set={**sets, **GAINS}), p


def friction_demand(run, p):
    """Peak wheel force over its friction limit μ N (N: half the weight) along nhpid's run:
    the torque's traction |τ|/r and half the lateral constraint force m v ω, combined."""
    heading = np.hypot(run.v[:, 0], run.v[:, 1])
    lateral = p["m"] * heading * np.abs(run.v[:, 2]) / 2
    traction = np.abs(run.inputs).max(axis=1) / p["r"]
    return float(np.max(np.hypot(traction, lateral)) / (MU * p["mass"] * 9.81 / 2))


def measure(model, data):
    """(q, v) of the spec from MuJoCo's state: the axle midpoint's x, y, the heading θ, their
    rates (world-frame linear velocity, yaw rate), the body-frame lateral velocity and the
    wheels' longitudinal slip speed."""
    x, y = data.qpos[0], data.qpos[1]
    w, qx, qy, qz = data.qpos[3:7]
    theta = np.arctan2(2 * (w * qz + qx * qy), 1 - 2 * (qy**2 + qz**2))
    dx, dy = data.qvel[0], data.qvel[1]
    R = data.xmat[model.body("chassis").id].reshape(3, 3)
    omega = (R @ data.qvel[3:6])[2]
    lateral = -np.sin(theta) * dx + np.cos(theta) * dy
    forward = np.cos(theta) * dx + np.sin(theta) * dy
    spin_r, spin_l = data.qvel[6], data.qvel[7]
    slip = max(abs(forward + HALF_TRACK * omega - RADIUS * spin_r),
               abs(forward - HALF_TRACK * omega - RADIUS * spin_l))
    return np.array([x, y, theta]), np.array([dx, dy, omega]), lateral, slip


def run_mujoco(s, model, t_end=T_END, rate=RATE):
    """The robot from the spec's initial condition under `s.controller()` at `rate` Hz."""
    data = mujoco.MjData(model)
    q0, v0, _ = s.initial_state()
    data.qpos[:3] = [q0[0], q0[1], RADIUS]
    data.qpos[3:7] = [np.cos(q0[2] / 2), 0, 0, np.sin(q0[2] / 2)]
    mujoco.mj_forward(model, data)
    ctl = s.controller()
    substeps = int(round(1 / (rate * model.opt.timestep)))
    samples = int(round(t_end * rate))
    out = {k: [] for k in ("t", "q", "v", "u", "lateral", "slip")}
    for k in range(samples + 1):
        q, v, lateral, slip = measure(model, data)
        out["t"].append(data.time)
        out["q"].append(q)
        out["v"].append(v)
        out["lateral"].append(lateral)
        out["slip"].append(slip)
        if k == samples:
            out["u"].append(out["u"][-1])
            break
        _, u = ctl.update(q, v, 1 / rate)
        data.ctrl[:] = u  # zero-order hold: the torques stay for the whole period
        out["u"].append(u)
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return {k: np.array(x) for k, x in out.items()}


def plot(mj, run, path):
    import matplotlib

    if not os.environ.get("DISPLAY"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    for i, name in enumerate(["x", "y", "θ"]):
        ax[0, 0].plot(mj["t"], mj["q"][:, i], label=f"{name} MuJoCo")
        ax[0, 0].plot(run.t, run.q[:, i], "--", label=f"{name} nhpid")
    ax[0, 0].set_xlabel("t [s]")
    ax[0, 0].legend(ncol=2)
    ax[0, 0].set_title("time response")
    ax[0, 1].plot(mj["q"][:, 0], mj["q"][:, 1], label="MuJoCo")
    ax[0, 1].plot(run.q[:, 0], run.q[:, 1], "--", label="nhpid")
    ax[0, 1].set_title("path")
    ax[0, 1].legend()
    ax[1, 0].plot(mj["t"], mj["u"][:, 0], label="τ_r MuJoCo")
    ax[1, 0].plot(mj["t"], mj["u"][:, 1], label="τ_l MuJoCo")
    ax[1, 0].plot(run.t, run.inputs[:, 0], "--", label="τ_r nhpid")
    ax[1, 0].plot(run.t, run.inputs[:, 1], "--", label="τ_l nhpid")
    ax[1, 0].set_title("wheel torques [N m]")
    ax[1, 0].legend()
    ax[1, 1].semilogy(mj["t"], np.abs(mj["lateral"]) + 1e-16, label="|lateral velocity|")
    ax[1, 1].semilogy(mj["t"], mj["slip"] + 1e-16, label="wheel slip speed")
    ax[1, 1].set_title("slip (MuJoCo) [m/s]")
    ax[1, 1].legend()
    fig.tight_layout()
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def main(argv=None):
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("--plot", default=str(ROOT / "out" / "mujoco_diffdrive.png"))
    args.add_argument("--t-end", type=float, default=T_END)
    a = args.parse_args(argv)
    model = build_model()
    s, p = matched_system(model)
    print(f"matched from MuJoCo: mass {p['mass']:.4f} kg, yaw inertia {p['yaw_inertia']:.5f} kg m², "
          f"wheel spin inertia {p['wheel_spin_inertia']:.5f} kg m²")
    print(f"spec values: m = {p['m']:.4f} (mass + 2 I_w/r²), J = {p['J']:.5f} (+ 2 I_w b²/r²), "
          f"r = {p['r']}, b = {p['b']}; gains {GAINS}")
    run = s.simulate(sample_rate=RATE, t_end=a.t_end)
    print(f"peak wheel force / (μ N) along nhpid's run: {friction_demand(run, p):.3f} (μ = {MU})")
    mj = run_mujoco(s, model, t_end=a.t_end)
    for name, q, v in [("MuJoCo", mj["q"][-1], mj["v"][-1]), ("nhpid ", run.q[-1], run.v[-1])]:
        print(f"{name} at t = {a.t_end}: x = {q[0]:+.3e}, y = {q[1]:+.4f}, sin θ = {np.sin(q[2]):+.3e}, "
              f"|v| = {np.linalg.norm(v):.3e}")
    print(f"MuJoCo: max |lateral velocity| {np.abs(mj['lateral']).max():.3e} m/s, "
          f"max wheel slip speed {mj['slip'].max():.3e} m/s")
    print(f"plot: {plot(mj, run, a.plot)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
