//! `nhpid.load` and `nhpid.System`: a loaded spec, its closed loop, and the commands on it.

use crate::args;
use crate::controller::Controller;
use crate::convert::{ArrayPair, Vector, array1, finite_vector, from_json, to_py, zeros};
use crate::errors::{self, SimulationError};
use crate::trajectory::Trajectory;
use clap::ValueEnum;
use nhpid::analysis::Probe;
use nhpid::cli::{Command, Route, apply_overrides, check_run_values, parse_override};
use nhpid::interp::{TapeSystem, initial_state};
use nhpid::load::{Loaded, model_from_source};
use nhpid_model::{BlockInputs, BlockKind, ModelOptions};
use nhpid_runtime::{SampledSystem, State, System as _};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use std::sync::{Arc, Mutex, MutexGuard};

/// The label and text of a spec given as a path or as its text: text when it contains a line
/// break or a `{` (a spec always does), else a path, labelled by `label`.
fn spec_source(
    spec: &str,
    label: impl FnOnce(&std::path::Path) -> String,
) -> PyResult<(String, String)> {
    if spec.contains('\n') || spec.contains('{') {
        return Ok(("<string>".to_string(), spec.to_string()));
    }
    let path = std::path::Path::new(spec);
    let source = std::fs::read_to_string(path)
        .map_err(|e| PyOSError::new_err(format!("cannot read `{spec}`: {e}")))?;
    Ok((label(path), source))
}

/// [`spec_source`] labelled as `nhpid generate` labels a file (relative to its crate).
pub fn spec_text(spec: &str) -> PyResult<(String, String)> {
    spec_source(spec, nhpid::cli::generate::stable_label)
}

/// Load a spec: a path to a ``.nhpid`` file, or the spec text itself (anything containing a line
/// break or ``{``).
///
/// ``set`` overrides parameters, gains, initial coordinates and velocities, as the command line's
/// ``--set NAME=VALUE`` does: ``set={"kp": 10, "x": 0.5, "Q": "rotvec(0.1, 0, 0)"}``.
/// ``route`` chooses how projections are computed (``"auto"``, ``"closed"``, ``"kkt"``,
/// ``"reduced"``, ``"nullspace"``, ``"recursive"``), as ``--route`` does.
///
/// Raises ``SpecError`` (the command line's diagnostic, with ``.line``, ``.column``, ``.code``)
/// for a spec with errors, ``ValueError`` (the command line's text) for a bad ``set`` value,
/// ``OSError`` for a file that cannot be read. The spec's warnings are issued as
/// ``UserWarning``.
#[pyfunction]
#[pyo3(signature = (path_or_text, *, set=None, route=None))]
pub fn load(
    py: Python<'_>,
    path_or_text: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
    route: Option<&str>,
) -> PyResult<System> {
    let spec: String = if let Ok(s) = path_or_text.cast::<PyString>() {
        s.extract::<String>()?
    } else {
        py.import("os")?
            .call_method1("fspath", (path_or_text,))?
            .extract()?
    };
    // Labelled as the command line labels a file: the path as given.
    let (label, source) = spec_source(&spec, |p| p.display().to_string())?;
    let route = match route {
        None => None,
        Some(r) => Route::from_str(r, true)
            .map_err(|_| {
                let names: Vec<String> = Route::value_variants()
                    .iter()
                    .filter_map(|v| Some(v.to_possible_value()?.get_name().to_string()))
                    .collect();
                PyValueError::new_err(format!(
                    "unknown route `{r}`; the routes are: {}",
                    names.join(", ")
                ))
            })?
            .to_model(),
    };
    let options = ModelOptions {
        route,
        ..Default::default()
    };
    let loaded = py
        .detach(|| model_from_source(&label, &source, &options))
        .map_err(|e| errors::load_error(py, e))?;
    if !loaded.warnings.is_empty() {
        let warn = py.import("warnings")?;
        warn.call_method1("warn", (loaded.warnings.trim_end(),))?;
    }
    let mut sys = TapeSystem::new(&loaded.model)
        .map_err(|e| SimulationError::new_err(format!("cannot compile the model's tapes: {e}")))?;
    let mut x0 = initial_state(loaded.model.system());
    let mut overrides = Vec::new();
    if let Some(set) = set {
        for (name, value) in set.iter() {
            let value = if value.is_instance_of::<PyString>() {
                value.str()?.to_string()
            } else {
                let x: f64 = value.extract().map_err(|_| {
                    PyValueError::new_err(format!(
                        "set: the value of {name} must be a number or a form such as \
                         'rotvec(a, b, c)'"
                    ))
                })?;
                format!("{x}")
            };
            overrides
                .push(parse_override(&format!("{name}={value}")).map_err(PyValueError::new_err)?);
        }
        apply_overrides(&mut sys, &mut x0, &overrides).map_err(PyValueError::new_err)?;
        check_run_values(&loaded, &sys).map_err(PyValueError::new_err)?;
    }
    let dims = Dims {
        config_len: sys.layout().config_len(),
        dim: sys.layout().dim(),
        inputs: sys.input_names().len(),
    };
    Ok(System {
        loaded: Arc::new(loaded),
        sys: Mutex::new(sys),
        dims,
        x0,
        overrides,
    })
}

/// A loaded spec and its closed loop (tape-backed: no compile step), with the values ``set``
/// gave to ``load``. Arrays go in and out as numpy ``float64`` arrays; ``q`` is the flat
/// configuration of ``q_names`` (a scalar factor is one slot, an ``SO3`` factor its rotation's
/// 9 entries row-major, ``SE2`` its ``x, y, theta``, ``SE3`` its rotation's 9 entries row-major
/// then its position), ``v`` and ``z`` are frame components in ``v_names`` order.
#[pyclass(module = "nhpid", frozen)]
pub struct System {
    loaded: Arc<Loaded>,
    sys: Mutex<TapeSystem>,
    dims: Dims,
    x0: State,
    /// The `set` values, as `--set` arguments (a sweep's report records them).
    overrides: Vec<nhpid::cli::Override>,
}

/// The lengths of a system's vectors, to check arguments against.
#[derive(Clone, Copy)]
struct Dims {
    /// `len(q_names)`.
    config_len: usize,
    /// `len(v_names)`.
    dim: usize,
    /// `len(input_names)`.
    inputs: usize,
}

/// The arguments of an evaluation, checked against the system (lengths, finite entries);
/// numpy arrays are read in place. An argument a method does not take is empty.
struct Point<'py> {
    q: Vector<'py>,
    v: Vector<'py>,
    z: Vector<'py>,
}

/// The names of a factor's configuration slots.
pub fn slot_names(f: &nhpid_runtime::FactorLayout) -> Vec<String> {
    let ops = f.kind.ops();
    let n = ops.config_len();
    let columns = ops.columns(&f.name);
    if columns.len() == n {
        return columns;
    }
    // A rigid motion's slots: the rotation's entries row-major, then the position.
    (0..n)
        .map(|k| match k {
            0..9 => format!("{}_{}{}", f.name, k / 3, k % 3),
            _ => format!("{}_{}", f.name, ["x", "y", "z"][(k - 9) % 3]),
        })
        .collect()
}

impl System {
    fn sys(&self) -> MutexGuard<'_, TapeSystem> {
        self.sys.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// `q`, and `v` and `z` where the method takes them, as a [`Point`].
    fn point<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        v: Option<&Bound<'py, PyAny>>,
        z: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Point<'py>> {
        let Dims {
            config_len, dim, ..
        } = self.dims;
        let optional = |name, x: Option<&Bound<'py, PyAny>>| match x {
            Some(x) => finite_vector(name, x, dim),
            None => Ok(Vector::Converted(Vec::new())),
        };
        Ok(Point {
            q: finite_vector("q", q, config_len)?,
            v: optional("v", v)?,
            z: optional("z", z)?,
        })
    }

    /// One block of the model at `inputs` (a failed evaluation is a `SimulationError`).
    fn block(&self, kind: BlockKind, inputs: BlockInputs<'_>) -> PyResult<Vec<f64>> {
        self.sys()
            .eval_block(kind, inputs)
            .map_err(errors::evaluation)
    }

    fn command(&self, name: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Command> {
        args::parse(args::argv(name, kwargs, &format!("System.{name}()"))?)
    }

    /// A dict of the command's JSON with its exit status.
    fn report<'py>(
        py: Python<'py>,
        doc: Bound<'py, PyAny>,
        exit_code: u8,
        meaning: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        py.import("nhpid._report")?
            .getattr("Report")?
            .call1((doc, exit_code, meaning))
    }
}

/// What the exit status of `nhpid certify` means.
fn verdict_meaning(v: nhpid::analysis::certify::Verdict) -> &'static str {
    use nhpid::analysis::certify::Verdict;
    match v {
        Verdict::Certified => {
            "certified: the theorem applies, its gain conditions hold and the direct check of W found no violation"
        }
        Verdict::Violation => {
            "violation: the theorem's gain conditions fail, or W > 0, dW/dt <= 0 is violated on the box"
        }
        Verdict::NotApplicable => {
            "not applicable: the theorem's hypotheses exclude this closed loop"
        }
    }
}

#[pymethods]
impl System {
    /// The spec's system name.
    #[getter]
    fn name(&self) -> String {
        self.sys().name().to_string()
    }

    /// The label of the spec in diagnostics (its path, or ``"<string>"``).
    #[getter]
    fn label(&self) -> String {
        self.loaded.label.clone()
    }

    /// The spec text.
    #[getter]
    fn source(&self) -> String {
        self.loaded.source.clone()
    }

    /// Names of the configuration slots, the columns of ``q`` (see the class docstring).
    #[getter]
    fn q_names(&self) -> Vec<String> {
        self.sys()
            .layout()
            .factors()
            .iter()
            .flat_map(slot_names)
            .collect()
    }

    /// Names of the frame velocities, the components of ``v``, ``z`` and the control ``γ``.
    #[getter]
    fn v_names(&self) -> Vec<String> {
        let sys = self.sys();
        sys.layout()
            .frame_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// The frame each velocity is taken in, in ``v_names`` order: ``"coordinate rate of x"`` for
    /// ``R`` and ``S1`` factors, ``"body velocity of Q (SO3)"`` for group factors
    /// (left-invariant frames: ``X_a(g) = g E_a``).
    #[getter]
    fn v_frames(&self) -> Vec<String> {
        let sys = self.sys();
        let mut out = Vec::new();
        for f in sys.layout().factors() {
            let ops = f.kind.ops();
            let what = if ops.is_vector_space() {
                format!("coordinate rate of {}", f.name)
            } else {
                format!("body velocity of {} ({})", f.name, ops.keyword())
            };
            out.extend(std::iter::repeat_n(what, ops.frame_dim()));
        }
        out
    }

    /// Names of the actuator inputs (``input`` items), the components of ``u``; empty when the
    /// control is the force covector itself.
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.sys().input_names()
    }

    /// The spec's parameters with their values (``set`` applied), gains excluded.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, x) in self.sys().params() {
            if !["kp", "kd", "ki"].contains(&name.as_str()) {
                d.set_item(name, x)?;
            }
        }
        Ok(d)
    }

    /// The gains ``kp``, ``kd``, ``ki`` (``set`` applied).
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, x) in self.sys().params() {
            if ["kp", "kd", "ki"].contains(&name.as_str()) {
                d.set_item(name, x)?;
            }
        }
        Ok(d)
    }

    /// The initial state ``(q, v, z)`` of the spec (``set`` applied; ``z = 0``).
    fn initial_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let x = &self.x0;
        PyTuple::new(py, [array1(py, &x.q), array1(py, &x.v), array1(py, &x.z)])
    }

    /// The closed loop's right-hand side at time ``t``: ``(v_dot, z_dot)``, the frame
    /// acceleration and the integral error's rate. With ``q_dot`` this is the whole vector field
    /// (for ``scipy.integrate.solve_ivp``). Entries that are not finite raise ``ValueError``; a
    /// failed evaluation raises ``SimulationError``.
    #[pyo3(signature = (q, v, z, t=0.0))]
    fn rhs<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        z: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<ArrayPair<'py>> {
        let p = self.point(q, Some(v), Some(z))?;
        let (v_dot, z_dot) = (zeros(py, self.dims.dim), zeros(py, self.dims.dim));
        self.sys()
            .rhs_at(
                t,
                &p.q,
                &p.v,
                &p.z,
                v_dot.readwrite().as_slice_mut()?,
                z_dot.readwrite().as_slice_mut()?,
            )
            .map_err(errors::evaluation)?;
        Ok((v_dot, z_dot))
    }

    /// The configuration's rate ``q_dot = Σ_a v_a X_a(q)`` in the slots of ``q`` (``v`` itself
    /// for ``R`` and ``S1`` factors).
    fn q_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.point(q, Some(v), None)?;
        let q_dot = zeros(py, self.dims.config_len);
        {
            let mut w = q_dot.readwrite();
            let out = w.as_slice_mut()?;
            let sys = self.sys();
            for (c, f, fac) in sys.layout().offsets() {
                let (cl, fd) = (fac.kind.config_len(), fac.kind.frame_dim());
                fac.kind
                    .ops()
                    .config_rate(&p.q[c..c + cl], &p.v[f..f + fd], &mut out[c..c + cl]);
            }
        }
        Ok(q_dot)
    }

    /// The plant's frame acceleration under actuator commands ``u`` (one per ``input_names``;
    /// without inputs, ``u`` is the applied force covector, one per ``v_names``): no
    /// controller, potential and constraint forces act.
    fn plant<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.point(q, Some(v), None)?;
        let Dims { dim, inputs, .. } = self.dims;
        let (gamma, u) = if inputs == 0 {
            (finite_vector("u", u, dim)?, Vector::Converted(Vec::new()))
        } else {
            (
                Vector::Converted(vec![0.0; dim]),
                finite_vector("u", u, inputs)?,
            )
        };
        let v_dot = zeros(py, dim);
        self.sys()
            .plant(&p.q, &p.v, &gamma, &u, v_dot.readwrite().as_slice_mut()?)
            .map_err(errors::evaluation)?;
        Ok(v_dot)
    }

    /// The Morse function ``V(q)`` (at time ``t`` for a tracking spec).
    #[pyo3(signature = (q, t=0.0))]
    fn morse(&self, q: &Bound<'_, PyAny>, t: f64) -> PyResult<f64> {
        let p = self.point(q, None, None)?;
        let inputs = BlockInputs {
            config: &p.q,
            time: &[t],
            ..Default::default()
        };
        finite(self.block(BlockKind::Morse, inputs)?[0], "V")
    }

    /// The PID control covector ``γ(q, v, z)`` (eq. PID; frame components, ``v_names`` order),
    /// at time ``t`` for a tracking spec.
    #[pyo3(signature = (q, v, z, t=0.0))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        z: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.point(q, Some(v), Some(z))?;
        let inputs = BlockInputs {
            config: &p.q,
            velocity: &p.v,
            integral: &p.z,
            time: &[t],
            ..Default::default()
        };
        let out = self.block(BlockKind::Pid, inputs)?;
        for x in &out {
            finite(*x, "γ")?;
        }
        Ok(array1(py, &out))
    }

    /// The actuator commands ``u`` that apply the control (one per ``input_names``; empty
    /// without inputs).
    #[pyo3(signature = (q, v, z, t=0.0))]
    fn actuators<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        z: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.point(q, Some(v), Some(z))?;
        let u = self
            .sys()
            .actuator_commands_at(t, &p.q, &p.v, &p.z)
            .map_err(errors::evaluation)?;
        Ok(array1(py, &u))
    }

    /// Simulate the closed loop from the initial state, as ``nhpid simulate`` does; returns a
    /// ``Trajectory``. Keyword arguments are the command's flags with their defaults:
    ///
    /// - ``t_end=30``: final time; ``at``: report times (a list of times and
    ///   ``"START:STEP:END"`` grids; default 201 evenly spaced);
    /// - ``method``: ``"dopri5"``, ``"rk4"`` or ``"lie4"`` (default: dopri5 on vector spaces,
    ///   lie4 with a rotation factor); ``dt=1e-3`` (fixed-step methods), ``rtol=1e-10``,
    ///   ``atol=1e-12`` (dopri5);
    /// - ``sample_rate``: run the sampled-data controller at that many Hz with a zero-order
    ///   hold; ``limit={"tau_r": 2.0}`` clips its commands (over the spec's ``limit`` items, with
    ///   conditional integration; ``no_anti_windup=True`` to compare);
    /// - ``open_loop=True``: the plant alone, ``inputs={"tau_r": 0.1}`` constant commands;
    /// - ``disturbance={"dx": 0.1}``: a constant covector on the plant by frame velocity;
    /// - ``no_integral=True``: PD only; ``lyapunov=(alpha, beta, gamma, sigma)``: monitor W;
    /// - ``project_initial=True``: replace ``v0`` by its projection onto D.
    ///
    /// The GIL is released while the run integrates. Raises ``ValueError`` for a bad argument
    /// (the command line's text), ``SimulationError`` when the run fails or leaves the
    /// constraint distribution.
    #[pyo3(signature = (**kwargs), text_signature = "(self, *, t_end=30.0, at=None, method=None, dt=0.001, rtol=1e-10, atol=1e-12, sample_rate=None, limit=None, no_anti_windup=False, open_loop=False, inputs=None, disturbance=None, no_integral=False, lyapunov=None, project_initial=False)")]
    fn simulate(&self, py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Trajectory> {
        let Command::Simulate(a) = self.command("simulate", kwargs)? else {
            unreachable!("argv names the simulate command")
        };
        let (sys, x0, loaded) = (self.sys().clone(), self.x0.clone(), self.loaded.clone());
        let run = py
            .detach(move || nhpid::cli::simulate::closed_loop(&a, &loaded.model, sys, x0, None))
            .map_err(errors::run_error)?;
        run.check().map_err(errors::simulation)?;
        let tracking = run.traj.last().reference.is_some();
        let rest = if tracking {
            None
        } else {
            let q = run.traj.last().state.q.clone();
            let sys = run.sys.clone();
            Some(py.detach(move || nhpid::cli::simulate::rest_point(&sys, &q)))
        };
        Trajectory::new(py, &run.sys, run.traj, rest)
    }

    /// The paper's gain certificate (``nhpid certify --json``) as a dict with the command's
    /// keys; ``.verdict`` is its verdict string, ``.exit_code`` the command's exit status (0
    /// certified, 1 violation, 2 not applicable) and ``.meaning`` what it means.
    ///
    /// Keyword arguments are the command's flags with their defaults: ``box={"x": (-1, 1)}``
    /// (χ₀; a rotation ``Q=(0, angle)``), ``samples=300``, ``refine=4``, ``seed=0``,
    /// ``lyapunov=(alpha, beta, gamma, sigma)``, ``compare=(lambda, mu)``,
    /// ``direct_samples=200``, ``radius=1.0``, ``critical_starts=32``, ``starts=8``,
    /// ``search=False``, ``decay="n"``, ``search_samples=200``, ``search_rounds=8``,
    /// ``verify_samples=1000``, ``runs=3``, ``t_end=10.0``. Releases the GIL.
    #[pyo3(signature = (**kwargs), text_signature = "(self, *, box=None, samples=300, refine=4, seed=0, lyapunov=None, compare=None, direct_samples=200, radius=1.0, critical_starts=32, starts=8, search=False, decay='n', search_samples=200, search_rounds=8, verify_samples=1000, runs=3, t_end=10.0)")]
    fn certify<'py>(
        &self,
        py: Python<'py>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Command::Certify(a) = self.command("certify", kwargs)? else {
            unreachable!("argv names the certify command")
        };
        let (loaded, sys, x0) = (self.loaded.clone(), self.sys().clone(), self.x0.clone());
        let cert = py
            .detach(move || {
                let probe = Probe::from_model_system(&loaded.model, sys);
                nhpid::cli::certify::certificate(&a, &probe, &x0)
            })
            .map_err(errors::usage)?;
        let doc = to_py(py, &cert)?;
        Self::report(
            py,
            doc,
            cert.verdict.exit_code(),
            verdict_meaning(cert.verdict),
        )
    }

    /// The D-critical set ``{P_D* dV = 0}`` (``nhpid critical --json``) as a dict with the
    /// command's keys (``.exit_code`` 0). Keyword arguments: ``box``, ``starts=64``, ``seed=0``,
    /// ``tol=1e-10``. Releases the GIL.
    #[pyo3(signature = (**kwargs), text_signature = "(self, *, box=None, starts=64, seed=0, tol=1e-10)")]
    fn critical<'py>(
        &self,
        py: Python<'py>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Command::Critical(a) = self.command("critical", kwargs)? else {
            unreachable!("argv names the critical command")
        };
        let (loaded, sys) = (self.loaded.clone(), self.sys().clone());
        let set = py
            .detach(move || {
                let probe = Probe::from_model_system(&loaded.model, sys);
                nhpid::cli::critical::critical_set(&a, &probe)
            })
            .map_err(errors::usage)?;
        let doc = to_py(py, &set)?;
        Self::report(py, doc, 0, "ok: the search ran")
    }

    /// A Monte Carlo sweep of initial conditions (and gains) (``nhpid sweep --json``) as a dict
    /// with the command's keys (``.exit_code`` 0). Keyword arguments are the command's flags:
    /// ``box={"x": (-1, 1)}`` (coordinates and frame velocities), ``gain_box={"kp": (5, 40)}``,
    /// ``t_end=20``, ``seed=0``, ``shard="I/N"``, ``tol=1e-2``, ``method``, ``dt=1e-2``,
    /// ``rtol=1e-6``, ``atol=1e-9``, ``lyapunov``, ``threads`` (default: all cores).
    /// Releases the GIL while the samples run.
    #[pyo3(signature = (samples=None, **kwargs), text_signature = "(self, samples=100, *, box=None, gain_box=None, t_end=20.0, seed=0, shard=None, tol=0.01, method=None, dt=0.01, rtol=1e-6, atol=1e-9, lyapunov=None, threads=None)")]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        samples: Option<&Bound<'py, PyAny>>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let all = match kwargs {
            Some(k) => k.copy()?,
            None => PyDict::new(py),
        };
        if let Some(n) = samples {
            all.set_item("samples", n)?;
        }
        let Command::Sweep(mut a) = self.command("sweep", Some(&all))? else {
            unreachable!("argv names the sweep command")
        };
        a.set = self.overrides.clone();
        let (loaded, sys) = (self.loaded.clone(), self.sys().clone());
        let report = py
            .detach(move || {
                let probe = Probe::from_model_system(&loaded.model, sys);
                nhpid::cli::sweep::sweep_report(&a, &loaded, probe, None)
            })
            .map_err(errors::usage)?;
        let text = serde_json::to_string(&report)
            .map_err(|e| PyValueError::new_err(format!("cannot serialise: {e}")))?;
        Self::report(py, from_json(py, &text)?, 0, "ok: the sweep ran")
    }

    /// The sampled-data controller of this system (the law the generated standalone
    /// controller runs): ``ctl.update(q, v, dt)`` once per sample. ``z_limit`` bounds the
    /// integral state's metric norm (anti-windup; ``None``: no limit). Options are keywords.
    #[pyo3(signature = (*, z_limit=None))]
    fn controller(&self, z_limit: Option<f64>) -> PyResult<Controller> {
        Controller::new(self.sys().clone(), z_limit)
    }

    fn __repr__(&self) -> String {
        format!(
            "<nhpid.System {} from {}: q {:?}, inputs {:?}>",
            self.name(),
            self.loaded.label,
            self.q_names(),
            self.input_names()
        )
    }
}

/// `x`, or `SimulationError` naming `what` when it is not finite.
fn finite(x: f64, what: &str) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(SimulationError::new_err(format!(
            "{what}: a result is not finite"
        )))
    }
}
