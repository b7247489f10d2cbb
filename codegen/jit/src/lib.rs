//! Native code for the symbolic core's tapes and the model's blocks, compiled at run time with
//! Cranelift.
//!
//! [`Compiler::compile_block`] turns a whole block of an `nhpid_model::Evaluator` — its tapes,
//! fixed-size LU factorisations and solves, matrix products, and the blocks it calls, inlined —
//! into one native function: nothing is dispatched or copied between steps at run time. A
//! [`TapeJit`] compiles single [`Tape`]s to functions `fn(inputs: *const f64, outputs: *mut
//! f64)`; a [`Kernel`] is a safe handle on one. The lowering is the interpreter's instruction
//! sequence one for one (sums and products left to right, integer powers by the same
//! square-and-multiply as `f64::powi`, the transcendental functions through the very Rust
//! functions the interpreter and the generated code call, the LU's pivoting and skipped updates
//! as the interpreter decides them), so the results are bitwise those of the interpreter.
//!
//! Memory: the compiled code lives in executable pages owned by its module; every kernel (or
//! block) holds a reference to it, and the pages are released when the last one is dropped.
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

mod block;
mod libcalls;
mod lower;
mod threshold;

pub use threshold::{MAX_CALLS, MIN_CALLS, block_ops, hot_after, hot_after_ops};

use cranelift_codegen::ir::{AbiParam, InstBuilder, types};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::FunctionBuilder;
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Module};
use nhpid_model::{BlockInputs, BlockView, EvalError, InputGroup};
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

/// How much work Cranelift spends on each function.
///
/// The default is what `examples/bench_simulate.rs` measured to pay on the shipped models (its
/// settings table): the tapes are straight-line code already simplified by the symbolic core, so
/// the e-graph optimiser finds little, while the register allocator decides how many of the
/// tape's values spill.
///
/// The default is `opt_level = "none"` with the backtracking register allocator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Settings {
    /// Cranelift's `opt_level = "speed"` (else `"none"`).
    pub optimise: bool,
    /// Cranelift's `regalloc_algorithm = "single_pass"` (else `"backtracking"`).
    pub single_pass_regalloc: bool,
}

/// The host's code generator, configured once and shared by every module it starts (detecting
/// the CPU's features and building the backend is the fixed part of a compile).
#[derive(Clone)]
pub struct Compiler {
    isa: cranelift_codegen::isa::OwnedTargetIsa,
}

impl Compiler {
    /// A code generator for the host with `settings`, or an error where Cranelift does not
    /// support it.
    pub fn new(settings: Settings) -> Result<Compiler, JitError> {
        let mut flags = settings::builder();
        let opt = if settings.optimise { "speed" } else { "none" };
        flags.set("opt_level", opt).map_err(err)?;
        let regalloc = if settings.single_pass_regalloc {
            "single_pass"
        } else {
            "backtracking"
        };
        flags.set("regalloc_algorithm", regalloc).map_err(err)?;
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
        Ok(Compiler { isa })
    }

    /// A fresh module: the tapes added to it are finalised (and freed) together.
    pub fn module(&self) -> Result<TapeJit, JitError> {
        let mut builder =
            JITBuilder::with_isa(self.isa.clone(), cranelift_module::default_libcall_names());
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

    /// Compiles a whole block (its steps and the blocks it calls) into one native function in
    /// a module of its own.
    pub fn compile_block(&self, view: &BlockView) -> Result<BlockCode, JitError> {
        let mut jit = self.module()?;
        let ptr = jit.module.target_config().pointer_type();
        let sig = &mut jit.ctx.func.signature;
        for _ in 0..3 {
            sig.params.push(AbiParam::new(ptr));
        }
        sig.returns.push(AbiParam::new(types::I32));
        let id = jit
            .module
            .declare_anonymous_function(&jit.ctx.func.signature)
            .map_err(err)?;
        let whats = {
            let mut b = FunctionBuilder::new(&mut jit.ctx.func, &mut jit.fctx);
            let params = lower::entry_params(&mut b);
            let (inputs, first, rest) = (params[0], params[1], params[2]);
            let mut e = lower::Emitter::new(b, &mut jit.module, &jit.libcalls);
            let lowered =
                block::BlockLowering::new(&mut e, inputs, ptr, view.inputs).and_then(|mut l| {
                    l.top(view, first, rest)?;
                    Some(std::mem::take(&mut l.whats))
                });
            // A malformed view leaves the function unfinished; it is dropped, never defined.
            if lowered.is_some() {
                e.finish();
            }
            lowered
        };
        let whats = whats.ok_or_else(|| {
            JitError(format!(
                "block `{}` reads a slot no step writes",
                view.kind.name()
            ))
        })?;
        jit.module
            .define_function(id, &mut jit.ctx)
            .map_err(|e| JitError(format!("{e:?}")))?;
        jit.module.clear_context(&mut jit.ctx);
        jit.module.finalize_definitions().map_err(err)?;
        let p = jit.module.get_finalized_function(id);
        let owner = Arc::new(CodeOwner {
            module: Mutex::new(Some(jit.module)),
        });
        Ok(BlockCode {
            // SAFETY: `p` is the entry of a function defined with the signature
            // `(ptr, ptr) -> i32` under the host's default calling convention, which is
            // `extern "C"`'s; it stays valid while `owner` (held by the block) lives.
            code: unsafe { std::mem::transmute::<*const u8, BlockFn>(p) },
            groups: view.inputs.to_vec(),
            n_outputs: view.outputs.output_len(),
            split: view.first_output_len.min(view.outputs.output_len()),
            whats,
            _owner: owner,
        })
    }

    /// Compiles `tapes` into one module: one kernel per tape, in order.
    pub fn compile(&self, tapes: &[&Tape]) -> Result<Vec<Kernel>, JitError> {
        let mut jit = self.module()?;
        for t in tapes {
            jit.add(t)?;
        }
        jit.finish()
    }
}

/// The signature of a compiled block: a pointer to one [`RawGroup`] per [`InputGroup`], where
/// its first output goes, where the rest go; 0, [`NON_FINITE`], the failing factorisation's code
/// or [`LENGTH_ERROR`] + a group returned.
type BlockFn = extern "C" fn(*const RawGroup, *mut f64, *mut f64) -> u32;

/// The return code of a block whose outputs (all written) are not all finite.
pub(crate) const NON_FINITE: u32 = 1 << 20;

/// How many input groups there are: the compiled code indexes its argument by `InputGroup`.
pub const INPUT_GROUPS: usize = nhpid_model::INPUT_GROUPS;

/// The return code of an input group of the wrong length: this plus the group's index.
pub(crate) const LENGTH_ERROR: u32 = 1 << 16;

/// One input group as compiled code reads it: where it starts and how long it is. The code
/// compares the length with the block's before it loads anything.
#[repr(C)]
#[derive(Clone, Copy)]
struct RawGroup {
    ptr: *const f64,
    len: usize,
}

impl RawGroup {
    #[inline]
    fn of(s: &[f64]) -> RawGroup {
        RawGroup {
            ptr: s.as_ptr(),
            len: s.len(),
        }
    }
}

/// Every input group of a block evaluation, indexed by [`InputGroup`], as compiled code reads
/// them (a group the block does not read may be empty).
#[derive(Clone, Copy)]
pub struct Groups<'a> {
    raw: [RawGroup; INPUT_GROUPS],
    _borrows: std::marker::PhantomData<&'a [f64]>,
}

impl<'a> Groups<'a> {
    /// The groups `by_group[g as usize]`.
    #[inline]
    pub fn new(by_group: [&'a [f64]; INPUT_GROUPS]) -> Groups<'a> {
        // Spelled out rather than `map`ped: this is on the closed loop's path, and the
        // optimiser then turns it into stores of the caller's slices.
        let [a, b, c, d, e, f, g, h, i, j, k] = by_group;
        let of = RawGroup::of;
        Groups {
            raw: [
                of(a),
                of(b),
                of(c),
                of(d),
                of(e),
                of(f),
                of(g),
                of(h),
                of(i),
                of(j),
                of(k),
            ],
            _borrows: std::marker::PhantomData,
        }
    }
}

/// One compiled block ([`Compiler::compile_block`]): what the interpreter computes for it,
/// tapes, factorisations and calls together.
pub struct BlockCode {
    code: BlockFn,
    /// The input groups the block reads, with their lengths, in slot order.
    groups: Vec<(InputGroup, usize)>,
    n_outputs: usize,
    /// The length of the block's first output ([`BlockView::first_output_len`]).
    split: usize,
    /// The `what` of each factorisation, by error code − 1.
    whats: Vec<&'static str>,
    _owner: Arc<CodeOwner>,
}

impl BlockCode {
    /// Evaluates into `outputs` exactly as [`Evaluator::eval`](nhpid_model::Evaluator::eval)'s
    /// interpreter does, with the same errors: a group of the wrong length, a singular
    /// factorisation (the outputs are then not written).
    ///
    /// # Panics
    /// If `outputs` is shorter than the block's.
    pub fn eval_inputs(&self, inputs: &BlockInputs, outputs: &mut [f64]) -> Result<(), EvalError> {
        self.eval_groups(&Groups::new(inputs.by_group()), outputs)
    }

    /// [`BlockCode::eval_inputs`] with the groups already laid out for the code: the caller that
    /// evaluates one block in a loop (the closed-loop rhs) builds them from its slices directly.
    ///
    /// # Panics
    /// If `outputs` is shorter than the block's.
    #[inline]
    pub fn eval_groups(&self, groups: &Groups, outputs: &mut [f64]) -> Result<(), EvalError> {
        assert!(
            outputs.len() >= self.n_outputs,
            "block called with {} outputs, needs {}",
            outputs.len(),
            self.n_outputs
        );
        let (first, rest) = outputs.split_at_mut(self.split);
        self.eval_split(groups, first, rest).map(|_finite| ())
    }

    /// [`BlockCode::eval_groups`] with the block's first output ([`BlockView::first_output_len`]
    /// values: `v_dot` of the rhs) written to `first` and the rest to `rest`; `Ok(false)` when an
    /// output is not finite (all of them written all the same), which spares a caller that needs
    /// finite values a pass over them.
    ///
    /// # Panics
    /// If `first` or `rest` is shorter than its part of the outputs.
    #[inline]
    pub fn eval_split(
        &self,
        groups: &Groups,
        first: &mut [f64],
        rest: &mut [f64],
    ) -> Result<bool, EvalError> {
        assert!(
            first.len() >= self.split && rest.len() >= self.n_outputs - self.split,
            "block called with {} + {} outputs, needs {} + {}",
            first.len(),
            rest.len(),
            self.split,
            self.n_outputs - self.split
        );
        // SAFETY: `code` was compiled by `Compiler::compile_block` from a view whose input
        // groups are `groups`; the code first checks that each group it reads has the view's
        // length (returning `LENGTH_ERROR` + the group otherwise, having loaded nothing), then
        // reads group `g` at `groups.raw[g].ptr[..groups.raw[g].len]` only, and writes
        // `first[..split]` and `rest[..n_outputs - split]` only (both checked above);
        // everything else lives in registers or Cranelift's own stack frame. The code stays
        // mapped while `_owner` lives and calls only the `extern "C"` functions of `libcalls`.
        let code = (self.code)(groups.raw.as_ptr(), first.as_mut_ptr(), rest.as_mut_ptr());
        match code {
            0 => Ok(true),
            NON_FINITE => Ok(false),
            c if c >= LENGTH_ERROR => Err(self.length_error(groups, (c - LENGTH_ERROR) as usize)),
            c => Err(EvalError::Singular {
                what: self
                    .whats
                    .get(c as usize - 1)
                    .copied()
                    .unwrap_or("native block"),
            }),
        }
    }

    /// The interpreter's error for group `g` of another length than the block reads.
    #[cold]
    fn length_error(&self, groups: &Groups, g: usize) -> EvalError {
        let &(group, expected) = self
            .groups
            .iter()
            .find(|(h, _)| *h as usize == g)
            .expect("the code names a group the block reads");
        EvalError::InputLength {
            group,
            got: groups.raw[g].len,
            expected,
        }
    }

    /// Evaluates into `outputs`; `inputs` holds one slice per input group of the block's view,
    /// in order. `Err(what)` names the factorisation found singular (the outputs are then not
    /// written).
    ///
    /// # Panics
    /// If there are not as many groups as the block reads, a group has another length than
    /// the block's, or `outputs` is shorter than the block's.
    pub fn eval(&self, inputs: &[&[f64]], outputs: &mut [f64]) -> Result<(), &'static str> {
        assert!(
            inputs.len() == self.groups.len(),
            "block called with {} groups, needs {}",
            inputs.len(),
            self.groups.len(),
        );
        let mut by_group: [&[f64]; INPUT_GROUPS] = [&[]; INPUT_GROUPS];
        for (&(g, _), s) in self.groups.iter().zip(inputs) {
            by_group[g as usize] = s;
        }
        match self.eval_groups(&Groups::new(by_group), outputs) {
            Ok(()) => Ok(()),
            Err(EvalError::Singular { what }) => Err(what),
            Err(e) => panic!("{e}"),
        }
    }

    /// The number of outputs the block writes.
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
    /// A module for the host with the default [`Settings`], or an error where Cranelift does
    /// not support it.
    pub fn new() -> Result<TapeJit, JitError> {
        Compiler::new(Settings::default())?.module()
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
        let lowered = {
            let mut b = FunctionBuilder::new(&mut self.ctx.func, &mut self.fctx);
            let (inputs, outputs) = lower::entry(&mut b);
            let mut e = lower::Emitter::new(b, &mut self.module, &self.libcalls);
            let mut src = lower::FromPointer {
                base: inputs,
                loaded: vec![None; tape.input_len()],
            };
            let stored = e.tape(tape, &mut src).and_then(|outs| {
                outs.into_iter()
                    .enumerate()
                    .try_for_each(|(i, v)| lower::store(&mut e.b, outputs, i, v))
            });
            e.b.ins().return_(&[]);
            e.finish();
            stored
        };
        if lowered.is_none() {
            self.module.clear_context(&mut self.ctx);
            return Err(JitError(
                "a tape reads a register it never writes".to_string(),
            ));
        }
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
    shareable::<BlockCode>();
};
