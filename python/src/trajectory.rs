//! `nhpid.Trajectory`: a simulated run as numpy arrays, one row per report time.

use crate::convert::{array1, array2, to_py};
use nhpid::analysis::certify::RestPoint;
use nhpid::interp::TapeSystem;
use nhpid_runtime::{Sample, SampledSystem, System, json};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A simulated run (``System.simulate``): numpy arrays with one row per report time. ``q``
/// has the columns ``q_names`` (the system's flat configuration), ``v``, ``z`` and ``control``
/// the columns ``v_names``, ``inputs`` the columns ``input_names``. ``to_json()`` is the
/// command line's ``--json`` document.
#[pyclass(module = "nhpid", frozen)]
pub struct Trajectory {
    traj: nhpid_runtime::Trajectory,
    /// The system's name.
    #[pyo3(get)]
    system: String,
    /// Report times, shape ``(n_t,)``.
    #[pyo3(get)]
    t: Py<PyAny>,
    /// Configurations, shape ``(n_t, len(q_names))``.
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Frame velocities, shape ``(n_t, n)``.
    #[pyo3(get)]
    v: Py<PyAny>,
    /// Integral errors, shape ``(n_t, n)``.
    #[pyo3(get)]
    z: Py<PyAny>,
    /// The Morse function ``V`` (at the tracking error when tracking), shape ``(n_t,)``.
    #[pyo3(get, name = "V")]
    morse: Py<PyAny>,
    /// The Lyapunov function ``W`` when monitored (``lyapunov=``), else ``None``.
    #[pyo3(get, name = "W")]
    lyapunov: Py<PyAny>,
    /// The control covector ``γ`` (held between samples in a sampled run), shape ``(n_t, n)``.
    #[pyo3(get)]
    control: Py<PyAny>,
    /// ``|γ|``, shape ``(n_t,)``.
    #[pyo3(get)]
    control_norm: Py<PyAny>,
    /// Actuator commands ``u``, shape ``(n_t, len(input_names))``.
    #[pyo3(get)]
    inputs: Py<PyAny>,
    /// ``|A(q) v|``, shape ``(n_t,)``.
    #[pyo3(get)]
    constraint_residual: Py<PyAny>,
    /// ``|A(q) z|``, shape ``(n_t,)``.
    #[pyo3(get)]
    integral_residual: Py<PyAny>,
    /// Kinetic energy ``½⟨v, v⟩``, shape ``(n_t,)``.
    #[pyo3(get)]
    kinetic_energy: Py<PyAny>,
    /// Potential energy ``U(q)``, shape ``(n_t,)``.
    #[pyo3(get)]
    potential_energy: Py<PyAny>,
    /// Kinetic plus potential energy, shape ``(n_t,)``.
    #[pyo3(get)]
    total_energy: Py<PyAny>,
    /// Largest ``|QᵀQ − I|`` over the rotation factors, shape ``(n_t,)``.
    #[pyo3(get)]
    orthogonality_error: Py<PyAny>,
    /// The reference configuration ``g_r(t)`` of a tracking spec, shape ``(n_t, len(q_names))``,
    /// else ``None``.
    #[pyo3(get)]
    reference: Py<PyAny>,
    /// Where the run came to rest, as the command line reports it (``None`` for a tracking
    /// spec): the nearest D-critical point ``q``, ``at`` (its coordinates as text), its
    /// ``residual``, ``distance`` from the final configuration, ``morse``, ``minimum_of_v`` …;
    /// ``text`` is the report's "comes to rest" line.
    #[pyo3(get)]
    rest: Py<PyAny>,
    /// Integrator counters: ``steps``, ``rhs_evals``, ``rejected``.
    #[pyo3(get)]
    stats: Py<PyAny>,
    /// Column names of ``q``.
    #[pyo3(get)]
    q_names: Vec<String>,
    /// Column names of ``v``, ``z``, ``control``.
    #[pyo3(get)]
    v_names: Vec<String>,
    /// Column names of ``inputs``.
    #[pyo3(get)]
    input_names: Vec<String>,
}

impl Trajectory {
    pub fn new(
        py: Python<'_>,
        sys: &TapeSystem,
        traj: nhpid_runtime::Trajectory,
        rest: Option<RestPoint>,
    ) -> PyResult<Trajectory> {
        let s = &traj.samples;
        let nt = s.len();
        let series = |f: &dyn Fn(&Sample) -> f64| {
            array1(py, &s.iter().map(f).collect::<Vec<_>>())
                .into_any()
                .unbind()
        };
        let rows = |f: &dyn Fn(&Sample) -> &[f64], cols: usize| {
            let flat: Vec<f64> = s.iter().flat_map(|x| f(x).iter().copied()).collect();
            array2(py, nt, cols, flat).into_any().unbind()
        };
        let layout = sys.layout();
        let (nq, n, k) = (layout.config_len(), layout.dim(), sys.input_names().len());
        let lyapunov = if s.iter().all(|x| x.lyapunov.is_some()) && nt > 0 {
            series(&|x| x.lyapunov.unwrap_or(f64::NAN))
        } else {
            py.None()
        };
        let reference = if s.iter().all(|x| x.reference.is_some()) && nt > 0 {
            rows(&|x| x.reference.as_deref().unwrap_or(&[]), nq)
        } else {
            py.None()
        };
        let rest = match rest {
            Some(r) => {
                let d = to_py(py, &r)?;
                d.set_item("text", r.describe())?;
                d.unbind()
            }
            None => py.None(),
        };
        let stats = PyDict::new(py);
        stats.set_item("steps", traj.stats.steps)?;
        stats.set_item("rhs_evals", traj.stats.rhs_evals)?;
        stats.set_item("rejected", traj.stats.rejected)?;
        let names = |v: Vec<&str>| v.iter().map(|s| s.to_string()).collect();
        Ok(Trajectory {
            system: traj.system.clone(),
            t: series(&|x| x.t),
            q: rows(&|x| &x.state.q, nq),
            v: rows(&|x| &x.state.v, n),
            z: rows(&|x| &x.state.z, n),
            morse: series(&|x| x.morse),
            lyapunov,
            control: rows(&|x| &x.control, n),
            control_norm: series(&|x| x.control_norm),
            inputs: rows(&|x| &x.inputs, k),
            constraint_residual: series(&|x| x.constraint_residual),
            integral_residual: series(&|x| x.integral_residual),
            kinetic_energy: series(&|x| x.kinetic_energy),
            potential_energy: series(&|x| x.potential_energy),
            total_energy: series(&|x| x.total_energy()),
            orthogonality_error: series(&|x| x.orthogonality_error),
            reference,
            rest,
            stats: stats.into_any().unbind(),
            q_names: layout
                .factors()
                .iter()
                .flat_map(crate::system::slot_names)
                .collect(),
            v_names: names(layout.frame_names()),
            input_names: sys.input_names(),
            traj,
        })
    }
}

#[pymethods]
impl Trajectory {
    /// The run as the command line's ``nhpid simulate --json`` writes it (compact JSON).
    fn to_json(&self) -> String {
        json::to_string(&self.traj)
    }

    /// The number of report times.
    fn __len__(&self) -> usize {
        self.traj.samples.len()
    }

    fn __repr__(&self) -> String {
        let last = self.traj.last();
        format!(
            "<nhpid.Trajectory of {}: {} samples, t = 0 … {}>",
            self.system,
            self.traj.samples.len(),
            last.t
        )
    }
}
