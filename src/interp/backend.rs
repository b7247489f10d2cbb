//! How a [`TapeSystem`](super::TapeSystem) evaluates its tapes: native code compiled at run time
//! (the default where Cranelift supports the host) or the interpreter, which stays the reference
//! and the fallback. `NHPID_NO_JIT=1` in the environment, or `--no-jit` on the command line,
//! selects the interpreter.

use nhpid_model::{BlockKernel, BlockView, Evaluator, KernelCompiler};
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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JitOptions {
    /// Cranelift's effort per function.
    pub settings: nhpid_jit::Settings,
    /// Interpreted evaluations of a block before it is compiled (`0`: on first use).
    pub hot_after: u32,
}

/// Interpreted evaluations of a block before the JIT compiles it. The rent-or-buy rule compiles
/// once the time spent interpreting reaches the compile's cost: that break-even count of calls,
/// which `examples/bench_simulate.rs` prints per model, is largest for the smallest model (the
/// unicycle, whose interpreter is already cheap), and this is about that count, so a short run of
/// a small model (a 1 s simulation) stays interpreted. Larger models break even after fewer calls
/// and so interpret longer than the rule asks before they compile.
pub const HOT_AFTER: u32 = 2048;

impl Default for JitOptions {
    fn default() -> JitOptions {
        JitOptions {
            settings: nhpid_jit::Settings::default(),
            hot_after: HOT_AFTER,
        }
    }
}

struct NativeBlock(nhpid_jit::BlockCode);

impl BlockKernel for NativeBlock {
    fn eval(&self, inputs: &[&[f64]], outputs: &mut [f64]) -> Result<(), &'static str> {
        self.0.eval(inputs, outputs)
    }
}

/// Compiles one block (with the blocks it calls inlined) into a module of its own, freed with
/// the evaluator.
struct BlockCompiler(nhpid_jit::Compiler);

impl KernelCompiler for BlockCompiler {
    fn compile(&self, block: &BlockView) -> Option<Box<dyn BlockKernel>> {
        let code = self.0.compile_block(block).ok()?;
        Some(Box::new(NativeBlock(code)))
    }
}

/// Installs the JIT on `eval` (blocks compile when hot); on a host Cranelift does not support,
/// leaves the interpreter in place and says so.
pub(super) fn install(
    eval: &mut Evaluator,
    options: JitOptions,
) -> Result<(), nhpid_jit::JitError> {
    let compiler = nhpid_jit::Compiler::new(options.settings)?;
    eval.set_compiler(Arc::new(BlockCompiler(compiler)), options.hot_after);
    Ok(())
}
