//! How a [`TapeSystem`](super::TapeSystem) evaluates its tapes: native code compiled at run time
//! (the default where Cranelift supports the host) or the interpreter, which stays the reference
//! and the fallback. `NHPID_NO_JIT=1` in the environment, or `--no-jit` on the command line,
//! selects the interpreter.

use nhpid_model::{Evaluator, TapeKernel};
use std::sync::atomic::{AtomicU8, Ordering};

/// The evaluation back end of a tape-backed system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// Every tape compiled to native code with Cranelift (`nhpid_jit`).
    Jit,
    /// The tape interpreter (`nhpid_sym::Tape::eval`).
    Interpreter,
}

/// The environment variable that, set to anything but `0` or empty, selects the interpreter.
pub const NO_JIT_ENV: &str = "NHPID_NO_JIT";

const UNSET: u8 = 0;
const JIT: u8 = 1;
const INTERPRETER: u8 = 2;

/// The process-wide choice made by [`Backend::set_default`] (the CLI's `--no-jit`).
static DEFAULT: AtomicU8 = AtomicU8::new(UNSET);

impl Backend {
    /// What [`TapeSystem::new`](super::TapeSystem::new) uses: the choice made with
    /// [`Backend::set_default`] if any, else the interpreter when `NHPID_NO_JIT` is set, else
    /// the JIT.
    pub fn default_choice() -> Backend {
        match DEFAULT.load(Ordering::Relaxed) {
            JIT => Backend::Jit,
            INTERPRETER => Backend::Interpreter,
            _ => Backend::from_env_value(std::env::var(NO_JIT_ENV).ok().as_deref()),
        }
    }

    /// The choice an `NHPID_NO_JIT` value makes (`None`: unset).
    pub fn from_env_value(value: Option<&str>) -> Backend {
        match value.map(str::trim) {
            None | Some("") | Some("0") => Backend::Jit,
            Some(_) => Backend::Interpreter,
        }
    }

    /// Sets the back end of every tape-backed system built afterwards in this process.
    pub fn set_default(backend: Backend) {
        let v = match backend {
            Backend::Jit => JIT,
            Backend::Interpreter => INTERPRETER,
        };
        DEFAULT.store(v, Ordering::Relaxed);
    }

    /// The name shown in reports (`jit`, `interpreter`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Jit => "jit",
            Backend::Interpreter => "interpreter",
        }
    }
}

struct NativeTape(nhpid_jit::Kernel);

impl TapeKernel for NativeTape {
    fn eval(&self, inputs: &[f64], outputs: &mut [f64]) {
        self.0.eval(inputs, outputs)
    }
}

/// Compiles every tape of `eval` to native code and installs the kernels; on a host or a tape
/// Cranelift cannot handle, leaves the interpreter in place and says so.
pub(super) fn compile(eval: &mut Evaluator) -> Result<(), nhpid_jit::JitError> {
    let mut jit = nhpid_jit::TapeJit::new()?;
    for tape in eval.tapes() {
        jit.add(tape)?;
    }
    let kernels = jit
        .finish()?
        .into_iter()
        .map(|k| Box::new(NativeTape(k)) as Box<dyn TapeKernel>)
        .collect();
    if eval.set_kernels(kernels) {
        Ok(())
    } else {
        Err(nhpid_jit::JitError(
            "one kernel per tape expected".to_string(),
        ))
    }
}
