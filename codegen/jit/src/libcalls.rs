//! The functions compiled code calls: thin `extern "C"` wrappers around the very `f64` methods
//! (and `nhpid_sym::stumpff`) the interpreter calls, so results agree bit for bit — `sin` is the
//! platform's `libm` `sin` either way, the wrapper only fixes the calling convention.

use crate::{JitError, err};
use cranelift_codegen::ir::{AbiParam, Signature, types};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module};
use nhpid_sym::Func;

extern "C" fn sin(x: f64) -> f64 {
    x.sin()
}
extern "C" fn cos(x: f64) -> f64 {
    x.cos()
}
extern "C" fn tan(x: f64) -> f64 {
    x.tan()
}
extern "C" fn exp(x: f64) -> f64 {
    x.exp()
}
extern "C" fn ln(x: f64) -> f64 {
    x.ln()
}
extern "C" fn atan(x: f64) -> f64 {
    x.atan()
}
extern "C" fn powf(x: f64, e: f64) -> f64 {
    x.powf(e)
}
extern "C" fn stumpff(k: u32, s: f64) -> f64 {
    nhpid_sym::stumpff(k, s)
}

/// `(symbol, address)` of every wrapper.
fn table() -> [(&'static str, *const u8); 8] {
    [
        ("nhpid_sin", sin as *const u8),
        ("nhpid_cos", cos as *const u8),
        ("nhpid_tan", tan as *const u8),
        ("nhpid_exp", exp as *const u8),
        ("nhpid_ln", ln as *const u8),
        ("nhpid_atan", atan as *const u8),
        ("nhpid_powf", powf as *const u8),
        ("nhpid_stumpff", stumpff as *const u8),
    ]
}

pub(crate) fn register(builder: &mut JITBuilder) {
    for (name, ptr) in table() {
        builder.symbol(name, ptr);
    }
}

/// The wrappers declared as imports of the module.
pub(crate) struct Imports {
    pub sin: FuncId,
    pub cos: FuncId,
    pub tan: FuncId,
    pub exp: FuncId,
    pub ln: FuncId,
    pub atan: FuncId,
    pub powf: FuncId,
    pub stumpff: FuncId,
}

impl Imports {
    pub(crate) fn declare(module: &mut JITModule) -> Result<Imports, JitError> {
        let mut unary = module.make_signature();
        unary.params.push(AbiParam::new(types::F64));
        unary.returns.push(AbiParam::new(types::F64));
        let mut binary = unary.clone();
        binary.params.push(AbiParam::new(types::F64));
        let mut order_then_value = module.make_signature();
        order_then_value.params.push(AbiParam::new(types::I32));
        order_then_value.params.push(AbiParam::new(types::F64));
        order_then_value.returns.push(AbiParam::new(types::F64));
        let mut import = |name: &str, sig: &Signature| {
            module
                .declare_function(name, Linkage::Import, sig)
                .map_err(err)
        };
        Ok(Imports {
            sin: import("nhpid_sin", &unary)?,
            cos: import("nhpid_cos", &unary)?,
            tan: import("nhpid_tan", &unary)?,
            exp: import("nhpid_exp", &unary)?,
            ln: import("nhpid_ln", &unary)?,
            atan: import("nhpid_atan", &unary)?,
            powf: import("nhpid_powf", &binary)?,
            stumpff: import("nhpid_stumpff", &order_then_value)?,
        })
    }

    /// The import computing `f` (every function but `Sqrt`, which is an instruction, and
    /// `Stumpff`, which takes its order too).
    pub(crate) fn unary(&self, f: Func) -> FuncId {
        match f {
            Func::Sin => self.sin,
            Func::Cos => self.cos,
            Func::Tan => self.tan,
            Func::Exp => self.exp,
            Func::Ln => self.ln,
            Func::Atan => self.atan,
            Func::Sqrt | Func::Stumpff(_) => unreachable!("lowered without a unary import"),
        }
    }
}
