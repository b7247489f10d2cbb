//! Native code for the symbolic core's tapes, compiled at run time with Cranelift.
//!
//! A [`TapeJit`] collects [`Tape`]s, lowers each to one native function
//! `fn(inputs: *const f64, outputs: *mut f64)` and finalises them together; a [`Kernel`] is a safe
//! handle on one of them. The lowering is the interpreter's instruction sequence one for one
//! (sums and products left to right, integer powers by the same square-and-multiply as
//! `f64::powi`, the transcendental functions through the very Rust functions the interpreter and
//! the generated code call), so a kernel's results are bitwise those of [`Tape::eval`].
//!
//! Memory: the compiled code lives in executable pages owned by the module; every kernel holds a
//! reference to it, and the pages are released when the last kernel is dropped.
//!
//! ```
//! use nhpid_sym::{Ctx, Program, SymbolKind, Tape};
//! let mut ctx = Ctx::new();
//! let x = ctx.symbol("x", SymbolKind::Coordinate);
//! let y = ctx.symbol("y", SymbolKind::Coordinate);
//! let (xy, s) = (ctx.mul2(x, y), ctx.sin(x));
//! let e = ctx.add2(xy, s);
//! let tape = Tape::from_program(&Program::new(&ctx, &[x, y], &[e]).unwrap());
//! let mut jit = nhpid_jit::TapeJit::new().unwrap();
//! let handle = jit.add(&tape).unwrap();
//! let kernels = jit.finish().unwrap();
//! let mut out = [0.0];
//! kernels[handle].eval(&[0.3, 2.0], &mut out);
//! assert_eq!(out[0], 0.3 * 2.0 + 0.3f64.sin());
//! ```

#![warn(missing_docs)]

mod libcalls;
mod lower;

use cranelift_codegen::ir::AbiParam;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Module};
use nhpid_sym::Tape;
use std::sync::{Arc, Mutex};

/// Why the native back end could not compile: the host is not supported, or Cranelift refused a
/// function (the caller falls back to the interpreter).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JitError(pub String);

impl std::fmt::Display for JitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "native code generation failed: {}", self.0)
    }
}

impl std::error::Error for JitError {}

fn err(e: impl std::fmt::Display) -> JitError {
    JitError(e.to_string())
}

/// The signature of every compiled tape: inputs in, outputs out, nothing returned.
type NativeFn = extern "C" fn(*const f64, *mut f64);

/// The module that owns the executable pages; frees them when dropped.
struct CodeOwner {
    /// `JITModule` is `Send` but not `Sync`; the mutex makes the owner shareable between the
    /// threads that call its functions (it is locked only once, on drop).
    module: Mutex<Option<JITModule>>,
}

impl Drop for CodeOwner {
    fn drop(&mut self) {
        let module = self.module.get_mut().ok().and_then(Option::take);
        if let Some(m) = module {
            // SAFETY: every function pointer into this module is held by a `Kernel` together
            // with an `Arc` of this owner, so when the owner drops no kernel is left to call
            // (or be executing) a function of it.
            unsafe { m.free_memory() };
        }
    }
}

/// One compiled tape: evaluates exactly what [`Tape::eval`] does, without a register file.
pub struct Kernel {
    code: NativeFn,
    n_inputs: usize,
    n_outputs: usize,
    _owner: Arc<CodeOwner>,
}

impl Kernel {
    /// Evaluates into `outputs`.
    ///
    /// # Panics
    /// If `inputs` is shorter than the tape's [`Tape::input_len`] or `outputs` than its
    /// [`Tape::output_len`] (as [`Tape::eval`] does).
    pub fn eval(&self, inputs: &[f64], outputs: &mut [f64]) {
        assert!(
            inputs.len() >= self.n_inputs && outputs.len() >= self.n_outputs,
            "kernel called with {} inputs / {} outputs, needs {} / {}",
            inputs.len(),
            outputs.len(),
            self.n_inputs,
            self.n_outputs
        );
        // SAFETY: `code` was compiled by `TapeJit::finish` from a tape that reads
        // `inputs[..n_inputs]` and writes `outputs[..n_outputs]` and nothing else (the lowering
        // addresses only those offsets), both checked above; the code stays mapped while
        // `_owner` lives, and it calls only the `extern "C"` functions of `libcalls`.
        (self.code)(inputs.as_ptr(), outputs.as_mut_ptr());
    }

    /// Number of inputs the kernel reads.
    pub fn input_len(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs the kernel writes.
    pub fn output_len(&self) -> usize {
        self.n_outputs
    }
}

/// Collects tapes and compiles them into one module.
pub struct TapeJit {
    module: JITModule,
    ctx: cranelift_codegen::Context,
    fctx: cranelift_frontend::FunctionBuilderContext,
    libcalls: libcalls::Imports,
    funcs: Vec<(FuncId, usize, usize)>,
}

impl TapeJit {
    /// A compiler for the host, or an error where Cranelift does not support it.
    pub fn new() -> Result<TapeJit, JitError> {
        let mut flags = settings::builder();
        flags.set("opt_level", "speed").map_err(err)?;
        // The IR is straight-line code built by `lower` from a well-formed tape; the verifier
        // would cost about a fifth of the compile time (callgrind) to re-check it every time.
        // The tests build with the verifier on (debug assertions).
        flags
            .set(
                "enable_verifier",
                if cfg!(debug_assertions) {
                    "true"
                } else {
                    "false"
                },
            )
            .map_err(err)?;
        flags.set("use_colocated_libcalls", "false").map_err(err)?;
        flags.set("is_pic", "false").map_err(err)?;
        let isa = cranelift_native::builder()
            .map_err(err)?
            .finish(settings::Flags::new(flags))
            .map_err(err)?;
        let mut builder = JITBuilder::with_isa(isa, cranelift_module::default_libcall_names());
        libcalls::register(&mut builder);
        let mut module = JITModule::new(builder);
        let libcalls = libcalls::Imports::declare(&mut module)?;
        Ok(TapeJit {
            ctx: module.make_context(),
            module,
            fctx: cranelift_frontend::FunctionBuilderContext::new(),
            libcalls,
            funcs: Vec::new(),
        })
    }

    /// Compiles `tape`; the returned index is its kernel's position in [`TapeJit::finish`]'s
    /// list.
    pub fn add(&mut self, tape: &Tape) -> Result<usize, JitError> {
        let ptr = self.module.target_config().pointer_type();
        self.ctx.func.signature.params.push(AbiParam::new(ptr));
        self.ctx.func.signature.params.push(AbiParam::new(ptr));
        let id = self
            .module
            .declare_anonymous_function(&self.ctx.func.signature)
            .map_err(err)?;
        lower::lower(
            tape,
            &mut self.ctx.func,
            &mut self.fctx,
            &mut self.module,
            &self.libcalls,
        );
        let defined = self.module.define_function(id, &mut self.ctx);
        self.module.clear_context(&mut self.ctx);
        defined.map_err(|e| JitError(format!("{e:?}")))?;
        self.funcs.push((id, tape.input_len(), tape.output_len()));
        Ok(self.funcs.len() - 1)
    }

    /// Finalises every added tape: one kernel per [`TapeJit::add`], in order.
    pub fn finish(mut self) -> Result<Vec<Kernel>, JitError> {
        self.module.finalize_definitions().map_err(err)?;
        let pointers: Vec<*const u8> = self
            .funcs
            .iter()
            .map(|(id, ..)| self.module.get_finalized_function(*id))
            .collect();
        let owner = Arc::new(CodeOwner {
            module: Mutex::new(Some(self.module)),
        });
        Ok(self
            .funcs
            .iter()
            .zip(pointers)
            .map(|(&(_, n_inputs, n_outputs), p)| Kernel {
                // SAFETY: `p` is the entry of a function defined with the signature
                // `(ptr, ptr) -> ()` under the host's default calling convention, which is
                // `extern "C"`'s; it stays valid while `owner` (held by the kernel) lives.
                code: unsafe { std::mem::transmute::<*const u8, NativeFn>(p) },
                n_inputs,
                n_outputs,
                _owner: owner.clone(),
            })
            .collect())
    }

    /// Whether Cranelift supports this host (the same test [`TapeJit::new`] makes).
    pub fn host_supported() -> bool {
        cranelift_native::builder().is_ok()
    }
}

// A kernel is shared by the threads of a sweep; the function pointer and the counts are plain
// data and the owner is `Sync` through its mutex.
const _: fn() = || {
    fn shareable<T: Send + Sync>() {}
    shareable::<Kernel>();
};
