//! `nhpid.Controller`: the sampled-data controller, the law the generated standalone controller
//! runs (`controller_step`, then the anti-windup clamp), on the tape-backed system.

use crate::convert::{ArrayPair, array1, first_non_finite, vector, zeros};
use crate::errors::ControlError;
use nhpid::interp::TapeSystem;
use nhpid_model::{BlockInputs, BlockKind};
use nhpid_runtime::{SampledSystem, System};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// What the controller keeps between samples.
struct State {
    sys: TapeSystem,
    /// The integral state `z` (frame components, in D).
    z: Vec<f64>,
    /// Where a sample writes the next `z` before it is accepted (kept to spare an allocation
    /// per sample).
    z_next: Vec<f64>,
    /// The controller's clock: the sum of the periods so far (a tracking spec's reference time).
    t: f64,
    /// Anti-windup: the largest metric norm of `z` (`None`: no limit).
    z_limit: Option<f64>,
}

/// The sampled-data controller of a system (``System.controller()``): call ``update(q, v, dt)``
/// once per sample with the measured configuration and frame velocities; it returns the control
/// and advances the integral state over the period, exactly as the generated standalone
/// controller's ``update`` does (``z_p = P_D(q) z``, ``γ = PID(q, v, z_p)``,
/// ``z ← z_p + dt·ż``, then ``|z|_G`` clamped to ``z_limit``). Failures raise ``ControlError``
/// and leave ``z`` unchanged.
#[pyclass(module = "nhpid")]
pub struct Controller {
    state: Mutex<State>,
    config_len: usize,
    dim: usize,
    inputs: usize,
}

fn invalid(what: &str) -> PyErr {
    // The generated controller's `ControlError::InvalidInput` text.
    ControlError::new_err(format!("invalid input `{what}`"))
}

impl Controller {
    pub fn new(sys: TapeSystem, z_limit: Option<f64>) -> PyResult<Controller> {
        if let Some(l) = z_limit
            && !(l >= 0.0 && l.is_finite())
        {
            return Err(invalid("z_limit"));
        }
        let layout = sys.layout();
        let (config_len, dim, inputs) =
            (layout.config_len(), layout.dim(), sys.input_names().len());
        Ok(Controller {
            state: Mutex::new(State {
                z: vec![0.0; dim],
                z_next: vec![0.0; dim],
                t: 0.0,
                z_limit,
                sys,
            }),
            config_len,
            dim,
            inputs,
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// One sample: writes `γ` and `u`, advances `z` (unchanged on error).
    pub fn step(
        &self,
        q: &[f64],
        v: &[f64],
        dt: f64,
        gamma: &mut [f64],
        u: &mut [f64],
    ) -> PyResult<()> {
        if first_non_finite(q).is_some() {
            return Err(invalid("q"));
        }
        if first_non_finite(v).is_some() {
            return Err(invalid("v"));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid("dt"));
        }
        let mut guard = self.lock();
        let s = &mut *guard;
        s.sys
            .controller_step(s.t, q, v, &s.z, dt, gamma, u, &mut s.z_next)
            .map_err(|e| ControlError::new_err(e.to_string()))?;
        if let Some(limit) = s.z_limit {
            clamp(&s.sys, q, &mut s.z_next, limit)?;
        }
        std::mem::swap(&mut s.z, &mut s.z_next);
        s.t += dt;
        Ok(())
    }
}

/// `z` scaled back to `limit` in the metric norm `√(zᵀ G(q) z)`.
fn clamp(sys: &TapeSystem, q: &[f64], z: &mut [f64], limit: f64) -> PyResult<()> {
    let g = sys
        .eval_block(
            BlockKind::Metric,
            BlockInputs {
                config: q,
                ..Default::default()
            },
        )
        .map_err(|e| ControlError::new_err(e.to_string()))?;
    let n = z.len();
    let norm2: f64 = (0..n)
        .map(|i| z[i] * (0..n).map(|j| g[i * n + j] * z[j]).sum::<f64>())
        .sum();
    if !norm2.is_finite() {
        return Err(ControlError::new_err("anti-windup: a result is not finite"));
    }
    let norm = norm2.sqrt();
    if norm > limit {
        z.iter_mut().for_each(|x| *x *= limit / norm);
    }
    Ok(())
}

#[pymethods]
impl Controller {
    /// One sample at the measured ``q`` (``len(q_names)`` numbers) and ``v`` (``len(v_names)``)
    /// with period ``dt`` seconds: returns ``(gamma, u)``, the control covector and the actuator
    /// commands (empty without ``input`` items), and advances ``z``. Entries that are not finite
    /// and ``dt <= 0`` raise ``ControlError``, as a singular matrix or a result that is not
    /// finite does; ``z`` is then unchanged.
    fn update<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<ArrayPair<'py>> {
        let q = vector("q", q, self.config_len)?;
        let v = vector("v", v, self.dim)?;
        // The results are written where Python receives them.
        let (gamma, u) = (zeros(py, self.dim), zeros(py, self.inputs));
        self.step(
            &q,
            &v,
            dt,
            gamma.readwrite().as_slice_mut()?,
            u.readwrite().as_slice_mut()?,
        )?;
        Ok((gamma, u))
    }

    /// Benchmark hook: `count` updates at `(q, v, dt)` from Rust, without Python in the loop;
    /// returns the wall-clock nanoseconds they took (`z` is restored afterwards).
    fn _time_rust_updates(
        &self,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        dt: f64,
        count: usize,
    ) -> PyResult<u128> {
        let q = vector("q", q, self.config_len)?.to_vec();
        let v = vector("v", v, self.dim)?.to_vec();
        let saved = {
            let s = self.lock();
            (s.z.clone(), s.t)
        };
        // As a Rust caller runs it: into buffers of its own.
        let (mut gamma, mut u) = (vec![0.0; self.dim], vec![0.0; self.inputs]);
        let started = std::time::Instant::now();
        for _ in 0..count {
            self.step(std::hint::black_box(&q), &v, dt, &mut gamma, &mut u)?;
            std::hint::black_box((&gamma, &u));
        }
        let elapsed = started.elapsed().as_nanos();
        let mut s = self.lock();
        (s.z, s.t) = saved;
        Ok(elapsed)
    }

    /// Forget the integral state (``z = 0``) and restart the clock.
    fn reset(&self) {
        let mut s = self.lock();
        s.z.iter_mut().for_each(|x| *x = 0.0);
        s.t = 0.0;
    }

    /// The integral state ``z`` (a copy); assigning sets it (every entry finite).
    #[getter]
    fn get_z<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.lock().z)
    }

    #[setter]
    fn set_z(&self, z: &Bound<'_, PyAny>) -> PyResult<()> {
        let z = vector("z", z, self.dim)?;
        if first_non_finite(&z).is_some() {
            return Err(invalid("z"));
        }
        self.lock().z = z.to_vec();
        Ok(())
    }

    /// The anti-windup limit of ``|z|_G`` (``None``: no limit); assignable.
    #[getter]
    fn get_z_limit(&self) -> Option<f64> {
        self.lock().z_limit
    }

    #[setter]
    fn set_z_limit(&self, limit: Option<f64>) -> PyResult<()> {
        if let Some(l) = limit
            && !(l >= 0.0 && l.is_finite())
        {
            return Err(invalid("z_limit"));
        }
        self.lock().z_limit = limit;
        Ok(())
    }

    /// Set a parameter or gain by its spec name (the controller's own copy; the ``System`` is
    /// unchanged). An unknown name, a fixed parameter or a value that is not finite raises
    /// ``ControlError``.
    fn set_param(&self, name: &str, value: f64) -> PyResult<()> {
        if !value.is_finite() {
            return Err(invalid("parameter value"));
        }
        self.lock()
            .sys
            .set_param(name, value)
            .map_err(|e| ControlError::new_err(e.to_string()))
    }

    /// The controller's parameters and gains by spec name.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, x) in self.lock().sys.params() {
            d.set_item(name, x)?;
        }
        Ok(d)
    }
}
