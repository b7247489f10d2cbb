//! How a [`TapeSystem`](super::TapeSystem) evaluates its tapes: native code compiled at run time
//! (the default where Cranelift supports the host) or the interpreter, which stays the reference
//! and the fallback. `NHPID_NO_JIT=1` in the environment, or `--no-jit` on the command line,
//! selects the interpreter.

use nhpid_model::{BlockInputs, BlockKernel, BlockView, EvalError, Evaluator, KernelCompiler};
use std::sync::Arc;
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

/// How the JIT back end compiles: Cranelift's settings, and how many interpreted evaluations
/// a block runs before its tapes are compiled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct JitOptions {
    /// Cranelift's effort per function.
    pub settings: nhpid_jit::Settings,
    /// Interpreted evaluations of every block before it is compiled (`Some(0)`: on first use);
    /// `None`, the default: each block's own break-even count ([`nhpid_jit::hot_after`]).
    pub hot_after: Option<u32>,
}

/// A block's native code as the evaluator holds it.
pub(super) struct NativeBlock(pub(super) nhpid_jit::BlockCode);

impl NativeBlock {
    /// The native code of `kernel`, when this back end compiled it.
    pub(super) fn of(kernel: Arc<dyn BlockKernel>) -> Option<Arc<NativeBlock>> {
        let any: Arc<dyn std::any::Any + Send + Sync> = kernel;
        any.downcast::<NativeBlock>().ok()
    }
}

impl BlockKernel for NativeBlock {
    fn eval(&self, inputs: &BlockInputs, outputs: &mut [f64]) -> Result<(), EvalError> {
        self.0.eval_inputs(inputs, outputs)
    }
}

/// Compiles one block (with the blocks it calls inlined) into a module of its own, freed with
/// the evaluator.
struct BlockCompiler {
    compiler: nhpid_jit::Compiler,
    hot_after: Option<u32>,
}

impl KernelCompiler for BlockCompiler {
    fn compile(&self, block: &BlockView) -> Option<Arc<dyn BlockKernel>> {
        let code = self.compiler.compile_block(block).ok()?;
        Some(Arc::new(NativeBlock(code)))
    }

    fn hot_after(&self, block: &BlockView) -> u32 {
        self.hot_after
            .unwrap_or_else(|| nhpid_jit::hot_after(block))
    }
}

/// Installs the JIT on `eval` (blocks compile when hot); on a host Cranelift does not support,
/// leaves the interpreter in place and says so.
pub(super) fn install(
    eval: &mut Evaluator,
    options: JitOptions,
) -> Result<(), nhpid_jit::JitError> {
    let compiler = nhpid_jit::Compiler::new(options.settings)?;
    eval.set_compiler(Arc::new(BlockCompiler {
        compiler,
        hot_after: options.hot_after,
    }));
    Ok(())
}
