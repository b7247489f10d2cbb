//! A [`System`] backed by the model's evaluation tapes: runs any spec with no compile step.
//!
//! `nhpid simulate` uses it; the generated code implements the same trait, so both share every
//! integrator and diagnostic, and the tests compare the two sample by sample.

use nhpid_model::{BlockInputs, BlockKernel, BlockKind, Evaluator, Model};
use nhpid_runtime::{
    FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, SampledSystem, State, System,
    SystemError,
};
use nhpid_spec::InitialValue;
use std::cell::RefCell;
use std::sync::{Arc, OnceLock};

mod backend;
pub use backend::{Backend, JitOptions, NO_JIT_ENV};

/// The tape-backed closed loop of one spec.
pub struct TapeSystem {
    name: String,
    eval: Arc<Evaluator>,
    backend: Backend,
    layout: Layout,
    param_names: Vec<String>,
    input_names: Vec<String>,
    /// Under-actuated (`option actuation = partial;`): the closed loop applies the PID force
    /// through the least-squares actuation map, `Σ u_i b_i` with `u = actuation(q, γ)`.
    through_inputs: bool,
    /// `option parameters = fixed;`: `set_param` refuses the spec's parameters, as the
    /// generated code (where they are constants) does.
    params_fixed: bool,
    params: Vec<f64>,
    gains: [f64; 3],
    disturbance: Vec<f64>,
    /// Output length of each block, by `BlockKind as usize` (0: absent): looked up on every
    /// evaluation, so an index rather than the evaluator's search.
    output_lens: [usize; BlockKind::ALL.len()],
    /// Each block's native code once the evaluator has compiled it, by `BlockKind as usize`:
    /// called directly, past the evaluator's lookup, hot counter and workspace.
    direct: [OnceLock<Arc<dyn BlockKernel>>; BlockKind::ALL.len()],
    /// The closed-loop rhs block's native code, once compiled: [`System::rhs_at`] hands it the
    /// state's slices and reads its outputs with nothing in between.
    direct_rhs: OnceLock<Arc<backend::NativeBlock>>,
    scratch: RefCell<(nhpid_model::Workspace, Vec<f64>)>,
}

impl Clone for TapeSystem {
    fn clone(&self) -> Self {
        TapeSystem {
            name: self.name.clone(),
            eval: self.eval.clone(),
            backend: self.backend,
            layout: self.layout.clone(),
            param_names: self.param_names.clone(),
            input_names: self.input_names.clone(),
            through_inputs: self.through_inputs,
            params_fixed: self.params_fixed,
            params: self.params.clone(),
            gains: self.gains,
            disturbance: self.disturbance.clone(),
            output_lens: self.output_lens,
            direct: self.direct.clone(),
            direct_rhs: self.direct_rhs.clone(),
            scratch: RefCell::new((
                self.eval.workspace(),
                vec![0.0; self.scratch.borrow().1.len()],
            )),
        }
    }
}

/// The runtime layout of a checked system.
pub fn layout_of(sys: &nhpid_spec::System) -> Layout {
    let factors = sys
        .factors
        .iter()
        .map(|f| FactorLayout {
            name: f.name.clone(),
            kind: runtime_kind(f.kind),
            velocities: f.velocities.clone(),
        })
        .collect();
    Layout::new(factors, sys.constraints.len())
}

/// The runtime's kind of a spec factor kind: the same keyword (a test checks that every spec
/// kind has one, with the same slot and frame counts).
pub fn runtime_kind(kind: nhpid_spec::FactorKind) -> FactorKind {
    FactorKind::from_keyword(kind.keyword())
        .unwrap_or_else(|| panic!("the runtime has no factor kind `{}`", kind.keyword()))
}

/// The spec's initial state (`z = 0`).
pub fn initial_state(sys: &nhpid_spec::System) -> State {
    let layout = layout_of(sys);
    let mut q = Vec::with_capacity(layout.config_len());
    for v in &sys.initial.config {
        match v {
            InitialValue::Scalar(x) => q.push(*x),
            InitialValue::Group(s) => q.extend(s),
        }
    }
    let n = layout.dim();
    State {
        q,
        v: sys.initial.velocity.clone(),
        z: vec![0.0; n],
    }
}

impl TapeSystem {
    /// Compile a model's tapes, to native code (each block when it becomes hot) unless
    /// [`Backend::default_choice`] says otherwise. Fails only on a symbolic error the model did
    /// not catch.
    pub fn new(model: &Model) -> Result<TapeSystem, nhpid_sym::SymError> {
        TapeSystem::with_backend(model, Backend::default_choice())
    }

    /// [`TapeSystem::new`] with an explicit back end. [`Backend::Jit`] falls back to the
    /// interpreter where Cranelift does not support the host ([`TapeSystem::backend`] tells).
    pub fn with_backend(
        model: &Model,
        backend: Backend,
    ) -> Result<TapeSystem, nhpid_sym::SymError> {
        TapeSystem::build(model, (backend == Backend::Jit).then(JitOptions::default))
    }

    /// A tape-backed system on the JIT with explicit `options` (Cranelift's settings, when a
    /// block compiles); falls back to the interpreter where Cranelift does not support the host.
    pub fn with_jit(model: &Model, options: JitOptions) -> Result<TapeSystem, nhpid_sym::SymError> {
        TapeSystem::build(model, Some(options))
    }

    fn build(model: &Model, jit: Option<JitOptions>) -> Result<TapeSystem, nhpid_sym::SymError> {
        let mut eval = Evaluator::new(model)?;
        let backend = match jit {
            Some(options) if backend::install(&mut eval, options).is_ok() => Backend::Jit,
            _ => Backend::Interpreter,
        };
        let sys = model.system();
        let n = model.dim();
        let longest = nhpid_model::BlockKind::ALL
            .iter()
            .filter_map(|k| eval.output_len(*k))
            .max()
            .unwrap_or(0);
        let gains = [
            sys.gains.kp.to_f64(),
            sys.gains.kd.to_f64(),
            sys.gains.ki.to_f64(),
        ];
        Ok(TapeSystem {
            name: sys.name.clone(),
            layout: layout_of(sys),
            param_names: sys.params.iter().map(|p| p.name.clone()).collect(),
            input_names: sys.inputs.iter().map(|i| i.name.clone()).collect(),
            through_inputs: !sys.inputs.is_empty() && !model.geometry().fully_actuated,
            params_fixed: sys.options.parameters == nhpid_spec::Parameters::Fixed,
            params: sys.params.iter().map(|p| p.default.to_f64()).collect(),
            gains,
            disturbance: if sys.disturbance.len() == n {
                sys.disturbance.clone()
            } else {
                vec![0.0; n]
            },
            output_lens: {
                let mut lens = [0; BlockKind::ALL.len()];
                for k in BlockKind::ALL {
                    lens[k as usize] = eval.output_len(k).unwrap_or(0);
                }
                lens
            },
            direct: Default::default(),
            direct_rhs: OnceLock::new(),
            scratch: RefCell::new((eval.workspace(), vec![0.0; longest])),
            eval: Arc::new(eval),
            backend,
        })
    }

    /// The back end that evaluates the tapes.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The blocks this system now calls straight into their native code (compiled, and
    /// evaluated through this system since), in [`BlockKind::ALL`]'s order.
    pub fn direct_blocks(&self) -> Vec<BlockKind> {
        BlockKind::ALL
            .into_iter()
            .filter(|&k| self.direct[k as usize].get().is_some())
            .collect()
    }

    /// The shared evaluator (for analysis tools that need other blocks).
    pub fn evaluator(&self) -> &Evaluator {
        &self.eval
    }

    fn inputs<'a>(&'a self, q: &'a [f64], v: &'a [f64], z: &'a [f64]) -> BlockInputs<'a> {
        BlockInputs {
            config: q,
            velocity: v,
            integral: z,
            params: &self.params,
            gains: &self.gains,
            disturbance: &self.disturbance,
            ..Default::default()
        }
    }

    /// Evaluate any block at a state, with the system's current parameters.
    pub fn eval_block(
        &self,
        kind: BlockKind,
        inputs: BlockInputs,
    ) -> Result<Vec<f64>, SystemError> {
        let len = self
            .eval
            .output_len(kind)
            .ok_or(SystemError::NonFinite { what: kind.name() })?;
        let mut out = vec![0.0; len];
        let inputs = BlockInputs {
            params: &self.params,
            gains: &self.gains,
            disturbance: &self.disturbance,
            ..inputs
        };
        let mut s = self.scratch.borrow_mut();
        self.eval_into(kind, &inputs, &mut s.0, &mut out)
            .map_err(to_system_error)?;
        Ok(out)
    }

    fn run(
        &self,
        kind: BlockKind,
        inputs: &BlockInputs,
        f: impl FnOnce(&[f64]),
    ) -> Result<(), SystemError> {
        let mut s = self.scratch.borrow_mut();
        let (ws, out) = &mut *s;
        let len = self.output_lens[kind as usize];
        self.eval_into(kind, inputs, ws, &mut out[..len])
            .map_err(to_system_error)?;
        if !out[..len].iter().all(|x| x.is_finite()) {
            return Err(SystemError::NonFinite { what: kind.name() });
        }
        f(&out[..len]);
        Ok(())
    }
}

impl TapeSystem {
    /// The fully actuated closed-loop rhs through its native code: what [`System::rhs_at`]
    /// computes through the evaluator (the same values, the same errors), from the state's
    /// slices as they are. (On a non-finite result `v_dot` and `z_dot` hold it, where the
    /// evaluator's path leaves them as they were; either way the call fails.)
    #[allow(clippy::too_many_arguments)] // System::rhs_at's arguments, and the code.
    fn native_rhs(
        &self,
        code: &nhpid_jit::BlockCode,
        time: &[f64; 1],
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        let groups = nhpid_jit::Groups::new([
            q,
            v,
            z,
            &self.params,
            &self.gains,
            &self.disturbance,
            &[],
            &[],
            &[],
            &[],
            time,
        ]);
        // Straight into `v_dot` and `z_dot`, the code testing that they are finite.
        let finite = code
            .eval_split(&groups, v_dot, z_dot)
            .map_err(to_system_error)?;
        if !finite {
            return Err(SystemError::NonFinite {
                what: BlockKind::Rhs.name(),
            });
        }
        Ok(())
    }

    /// Evaluates block `kind` into `out` (its output length): straight into its native code
    /// once compiled, else through the evaluator (which counts the call and compiles the block
    /// when it becomes hot, after which this takes the native code for later calls).
    #[inline]
    fn eval_into(
        &self,
        kind: BlockKind,
        inputs: &BlockInputs,
        ws: &mut nhpid_model::Workspace,
        out: &mut [f64],
    ) -> Result<(), nhpid_model::EvalError> {
        let slot = &self.direct[kind as usize];
        if let Some(k) = slot.get() {
            return k.eval(inputs, out);
        }
        let r = self.eval.eval(kind, inputs, ws, out);
        if let Some(k) = self.eval.compiled_kernel(kind) {
            let _ = slot.set(k);
        }
        r
    }
}

fn to_system_error(e: nhpid_model::EvalError) -> SystemError {
    match e {
        nhpid_model::EvalError::Singular { what } => SystemError::Singular { what },
        nhpid_model::EvalError::InputLength { expected, got, .. } => {
            SystemError::Shape { expected, got }
        }
        nhpid_model::EvalError::MissingBlock(_) => SystemError::NonFinite {
            what: "block inputs",
        },
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

impl System for TapeSystem {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn reference(&self, t: f64) -> Option<Result<Vec<f64>, SystemError>> {
        if !self.eval.has_block(BlockKind::Reference) {
            return None;
        }
        let nq = self.layout.config_len();
        let time = [t];
        let inputs = BlockInputs {
            time: &time,
            ..self.inputs(&[], &[], &[])
        };
        let mut g = Vec::new();
        Some(
            self.run(BlockKind::Reference, &inputs, |out| g = out[..nq].to_vec())
                .map(|()| g),
        )
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn params(&self) -> Vec<(String, f64)> {
        let mut p: Vec<(String, f64)> = self
            .param_names
            .iter()
            .cloned()
            .zip(self.params.iter().copied())
            .collect();
        p.extend(
            ["kp", "kd", "ki"]
                .iter()
                .map(|s| s.to_string())
                .zip(self.gains),
        );
        p
    }

    fn set_param(&mut self, name: &str, value: f64) -> Result<(), SystemError> {
        if let Some(i) = self.param_names.iter().position(|p| p == name) {
            if self.params_fixed {
                return Err(SystemError::FixedParam {
                    name: name.to_string(),
                });
            }
            self.params[i] = value;
            return Ok(());
        }
        if let Some(i) = ["kp", "kd", "ki"].iter().position(|g| *g == name) {
            self.gains[i] = value;
            return Ok(());
        }
        let known: Vec<String> = self.params().into_iter().map(|(n, _)| n).collect();
        Err(SystemError::UnknownParam {
            name: name.to_string(),
            known: known.join(", "),
        })
    }

    fn disturbance(&self) -> Vec<f64> {
        self.disturbance.clone()
    }

    fn set_disturbance(&mut self, frame_index: usize, value: f64) {
        self.disturbance[frame_index] = value;
    }

    fn rhs(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        self.rhs_at(0.0, q, v, z, v_dot, z_dot)
    }

    fn rhs_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        let n = v.len();
        let time = [t];
        if let Some(native) = self.direct_rhs.get() {
            return self.native_rhs(&native.0, &time, q, v, z, v_dot, z_dot);
        }
        let inputs = BlockInputs {
            time: &time,
            ..self.inputs(q, v, z)
        };
        if self.through_inputs {
            // Under-actuated: the plant gets what the inputs can apply, not γ itself.
            let u = self.actuator_commands_at(t, q, v, z)?;
            let zero = vec![0.0; n];
            SampledSystem::plant(self, q, v, &zero, &u, v_dot)?;
            return self.run(BlockKind::Integral, &inputs, |out| {
                z_dot.copy_from_slice(out)
            });
        }
        self.run(BlockKind::Rhs, &inputs, |out| {
            v_dot.copy_from_slice(&out[..n]);
            z_dot.copy_from_slice(&out[n..2 * n]);
        })?;
        if let Some(native) = self
            .eval
            .compiled_kernel(BlockKind::Rhs)
            .and_then(backend::NativeBlock::of)
        {
            let _ = self.direct_rhs.set(native);
        }
        Ok(())
    }

    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
        self.observe_at(0.0, q, v, z)
    }

    fn observe_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Observation, SystemError> {
        let n = v.len();
        let m = self.layout.constraints();
        let mut obs = None;
        let time = [t];
        let inputs = BlockInputs {
            time: &time,
            ..self.inputs(q, v, z)
        };
        self.run(BlockKind::Observe, &inputs, |out| {
            obs = Some(Observation {
                morse: out[0],
                kinetic_energy: out[1],
                control: out[2..2 + n].to_vec(),
                constraint_residual: norm(&out[2 + n..2 + n + m]),
                integral_residual: norm(&out[2 + n + m..2 + n + 2 * m]),
            });
        })?;
        Ok(obs.expect("observe block ran"))
    }

    fn lyapunov(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        self.lyapunov_at(0.0, q, v, z, c)
    }

    fn lyapunov_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        let l = [c.alpha, c.beta, c.gamma, c.sigma];
        let time = [t];
        let inputs = BlockInputs {
            lyapunov: &l,
            time: &time,
            ..self.inputs(q, v, z)
        };
        let mut w = 0.0;
        self.run(BlockKind::Lyapunov, &inputs, |out| w = out[0])?;
        Ok(w)
    }

    fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
        let n = w.len();
        let inputs = self.inputs(q, &[], &[]);
        let _ = self.run(BlockKind::Constraints, &inputs, |a| {
            for (r, o) in out.iter_mut().enumerate() {
                *o = (0..n).map(|k| a[r * n + k] * w[k]).sum();
            }
        });
    }

    fn potential_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
        let v = vec![0.0; self.layout.dim()];
        let mut u = 0.0;
        self.run(BlockKind::Energy, &self.inputs(q, &v, &[]), |out| {
            u = out[1]
        })?;
        Ok(u)
    }

    fn actuator_commands(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Vec<f64>, SystemError> {
        self.actuator_commands_at(0.0, q, v, z)
    }

    fn actuator_commands_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Vec<f64>, SystemError> {
        if self.input_names.is_empty() {
            return Ok(Vec::new());
        }
        let mut gamma = Vec::new();
        let time = [t];
        let at = BlockInputs {
            time: &time,
            ..self.inputs(q, v, z)
        };
        self.run(BlockKind::Pid, &at, |out| gamma = out.to_vec())?;
        let inputs = BlockInputs {
            covector: &gamma,
            ..self.inputs(q, v, z)
        };
        let mut u = Vec::new();
        self.run(BlockKind::Actuation, &inputs, |out| u = out.to_vec())?;
        Ok(u)
    }
}

impl SampledSystem for TapeSystem {
    fn input_names(&self) -> Vec<String> {
        self.input_names.clone()
    }

    fn controller_step(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        h: f64,
        gamma: &mut [f64],
        u: &mut [f64],
        z_next: &mut [f64],
    ) -> Result<(), SystemError> {
        let (n, k) = (v.len(), u.len());
        let time = [t];
        let inputs = BlockInputs {
            sample_period: &[h],
            time: &time,
            ..self.inputs(q, v, z)
        };
        self.run(BlockKind::ControllerStep, &inputs, |out| {
            gamma.copy_from_slice(&out[..n]);
            u.copy_from_slice(&out[n..n + k]);
            z_next.copy_from_slice(&out[n + k..2 * n + k]);
        })
    }

    fn plant(
        &self,
        q: &[f64],
        v: &[f64],
        gamma: &[f64],
        u: &[f64],
        v_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        let inputs = BlockInputs {
            covector: gamma,
            actuators: u,
            ..self.inputs(q, v, &[])
        };
        self.run(BlockKind::Plant, &inputs, |out| v_dot.copy_from_slice(out))
    }
}
