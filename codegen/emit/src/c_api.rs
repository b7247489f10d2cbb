//! The standalone controller's C ABI: `extern "C"` functions over caller-provided storage, and
//! the C header that declares them.
//!
//! One description ([`CApi`]) holds the sizes, the slot names, the error codes and every
//! function's parameters; the Rust side ([`CApi::rust_tokens`]) and the header
//! ([`CApi::header`]) are both printed from it, so the two cannot disagree. A maintained header
//! generator (cbindgen) would read the Rust back, but the sizes, names and slot tables the header
//! states are already in hand here, and cbindgen cannot state an opaque storage size computed by
//! the Rust compiler either; the Rust side asserts at compile time that the controller fits the
//! storage the header declares.

use crate::controller::Float;
use crate::expr::ident;
use crate::layout::SystemNames;
use crate::target::Target;
use nhpid_model::Model;
use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

/// One error code per `ControlError` variant, plus a null pointer: `(C suffix, variant, code,
/// meaning)`. The Rust `match` over the variants has no wildcard, so a new variant without a code
/// does not compile.
const ERRORS: [(&str, Option<&str>, i32, &str); 6] = [
    ("ERR_NULL", None, -1, "a pointer argument is NULL"),
    (
        "ERR_SINGULAR",
        Some("Singular"),
        1,
        "a matrix the law factorises is singular at this configuration",
    ),
    (
        "ERR_NON_FINITE",
        Some("NonFinite"),
        2,
        "a result is not finite (an input far outside the model's domain)",
    ),
    (
        "ERR_INVALID_INPUT",
        Some("InvalidInput"),
        3,
        "an input is not finite, or dt is not positive",
    ),
    (
        "ERR_UNKNOWN_PARAM",
        Some("UnknownParam"),
        4,
        "set_param: no parameter of that name (or the name is not UTF-8)",
    ),
    (
        "ERR_INVALID_PARAM",
        Some("InvalidParam"),
        5,
        "a value the law cannot use (a gain outside its rule, a limit not positive, an index out of range)",
    ),
];

/// A parameter type of a C function, in both languages.
#[derive(Clone, Copy)]
enum Ty {
    Ctl,
    Real,
    ConstRealPtr,
    RealPtr,
    U8Ptr,
    ConstCharPtr,
    Size,
}

impl Ty {
    fn c(self, real: &str, prefix: &str) -> String {
        match self {
            Ty::Ctl => format!("{prefix}ctl *"),
            Ty::Real => format!("{real} "),
            Ty::ConstRealPtr => format!("const {real} *"),
            Ty::RealPtr => format!("{real} *"),
            Ty::U8Ptr => "uint8_t *".into(),
            Ty::ConstCharPtr => "const char *".into(),
            Ty::Size => "size_t ".into(),
        }
    }

    /// The Rust type, `real` the scalar type.
    fn rust(self, real: &Ident) -> TokenStream {
        match self {
            Ty::Ctl => quote!(*mut CtlStorage),
            Ty::Real => quote!(#real),
            Ty::ConstRealPtr => quote!(*const #real),
            Ty::RealPtr => quote!(*mut #real),
            Ty::U8Ptr => quote!(*mut u8),
            Ty::ConstCharPtr => quote!(*const core::ffi::c_char),
            Ty::Size => quote!(usize),
        }
    }
}

/// One exported function: its name after the prefix, its parameters, its doc and its Rust body.
struct Function {
    name: &'static str,
    params: Vec<(&'static str, Ty)>,
    doc: Vec<String>,
    body: TokenStream,
}

/// The C ABI of one controller.
pub struct CApi {
    /// Symbol prefix (`diffdrive_`), lower case; the macros' prefix is its upper case.
    prefix: String,
    /// The scalar type in C (`double`, `float`).
    real: &'static str,
    /// The scalar type in Rust (`f64`, `f32`).
    rust_real: Ident,
    config_len: usize,
    dim: usize,
    inputs: usize,
    commands: usize,
    /// Length of the opaque storage, in reals.
    storage_len: usize,
    q_names: Vec<String>,
    v_names: Vec<String>,
    input_names: Vec<String>,
    param_names: Vec<String>,
    tracking: bool,
    /// The parameters some spec limit reads (`set_param` re-evaluates those limits).
    limit_params: Vec<String>,
    type_name: String,
    module: String,
}

impl CApi {
    /// The description for `model`; `prefix` (without the trailing `_`) defaults to the system
    /// name in lower case.
    pub fn new(model: &Model, float: Float, prefix: Option<&str>) -> CApi {
        let names = SystemNames::new(model);
        let sys = model.system();
        let layout = sys.slot_layout();
        let dim = model.dim();
        let inputs = model.syms().actuators.len();
        let commands = if inputs > 0 { inputs } else { dim };
        let stem = prefix.map_or_else(|| sys.name.to_lowercase(), str::to_string);
        // The controller's fields, all of the float type: the settable parameters, three gains,
        // `Option<real>` for `z_limit` (two reals), the limits and `z`.
        let storage_len = names.param_struct_fields().len() + 3 + 2 + commands + dim;
        CApi {
            prefix: format!("{stem}_"),
            real: match float {
                Float::F64 => "double",
                Float::F32 => "float",
            },
            rust_real: Target::controller(float).real(),
            config_len: model.syms().config.len(),
            dim,
            inputs,
            commands,
            storage_len,
            q_names: layout.q.iter().map(|s| s.name.clone()).collect(),
            v_names: layout.v.iter().map(|s| s.name.clone()).collect(),
            input_names: sys.inputs.iter().map(|i| i.name.clone()).collect(),
            param_names: names.settable().0,
            tracking: model.tracking().is_some(),
            limit_params: crate::controller::params_limits_read(model, &names),
            type_name: format!("{}Controller", names.type_name),
            module: names.module.clone(),
        }
    }

    fn macro_prefix(&self) -> String {
        self.prefix.to_uppercase()
    }

    /// The exported functions, in header order.
    fn functions(&self) -> Vec<Function> {
        vec![
            self.init(),
            self.update(),
            self.reset(),
            self.set_param(),
            self.set_limit(),
        ]
    }

    /// `init`: the controller written into the caller's storage.
    fn init(&self) -> Function {
        Function {
            name: "init",
            params: vec![("ctl", Ty::Ctl)],
            doc: vec![
                "Writes a controller with the spec's parameters, gains and limits, z = 0, into"
                    .into(),
                "the caller's storage (no heap). Call it before any other function.".into(),
            ],
            body: quote! {
                if ctl.is_null() {
                    return ERR_NULL;
                }
                __nhpid_comment!("SAFETY: `ctl` is not null (checked) and, by the caller's contract, points to");
                __nhpid_comment!("writable storage of the declared type, which the assertion above shows is large");
                __nhpid_comment!("and aligned enough for the controller.");
                unsafe {
                    ctl.cast::<Controller>().write(Controller::default());
                }
                OK
            },
        }
    }

    /// The parameters of `update`: `t` only for a tracking controller.
    fn update_params(&self) -> Vec<(&'static str, Ty)> {
        let mut params = vec![
            ("ctl", Ty::Ctl),
            ("q", Ty::ConstRealPtr),
            ("v", Ty::ConstRealPtr),
        ];
        if self.tracking {
            params.push(("t", Ty::Real));
        }
        params.extend([
            ("dt", Ty::Real),
            ("gamma", Ty::RealPtr),
            ("u", Ty::RealPtr),
            ("saturated", Ty::U8Ptr),
        ]);
        params
    }

    /// `update`: one sample, from the caller's arrays into the caller's arrays.
    fn update(&self) -> Function {
        let (n, cl, k, kc) = (
            Literal::usize_unsuffixed(self.dim),
            Literal::usize_unsuffixed(self.config_len),
            Literal::usize_unsuffixed(self.inputs),
            Literal::usize_unsuffixed(self.commands),
        );
        let real = &self.rust_real;
        let p = self.macro_prefix();
        let t_arg = if self.tracking { quote!(t,) } else { quote!() };
        let (u_unused, u_check, u_write) = if self.inputs > 0 {
            (
                quote!(),
                quote!(|| u.is_null()),
                quote!(u.cast::<[#real; #k]>().write(out.u);),
            )
        } else {
            (
                quote! {
                    __nhpid_comment!("No inputs: `u` is neither read nor written.");
                    let _ = u;
                },
                quote!(),
                quote!(),
            )
        };
        Function {
            name: "update",
            params: self.update_params(),
            doc: vec![
                format!("One sample: reads q[{p}CONFIG_LEN] and v[{p}DIM]; writes gamma[{p}DIM],"),
                format!("u[{p}INPUTS] (unused and may be NULL when {p}INPUTS is 0) and"),
                format!("saturated[{p}COMMANDS] (1: clipped at its limit). Returns {p}OK, or an"),
                "error code with the outputs and the integral state unchanged.".into(),
            ],
            body: quote! {
                #u_unused
                if ctl.is_null() || q.is_null() || v.is_null() || gamma.is_null() || saturated.is_null() #u_check {
                    return ERR_NULL;
                }
                __nhpid_comment!("SAFETY: none is null (checked); by the caller's contract `ctl` was initialised");
                __nhpid_comment!("by `init`, `q` and `v` point to the header's number of readable reals, and none");
                __nhpid_comment!("of them overlaps the controller's storage.");
                let (c, q, v) = unsafe {
                    (
                        &mut *ctl.cast::<Controller>(),
                        &*q.cast::<[#real; #cl]>(),
                        &*v.cast::<[#real; #n]>(),
                    )
                };
                match c.update(q, v, #t_arg dt) {
                    Ok(out) => {
                        __nhpid_comment!("SAFETY: not null (checked); by the caller's contract the outputs have the");
                        __nhpid_comment!("header's number of writable slots each.");
                        unsafe {
                            gamma.cast::<[#real; #n]>().write(out.gamma);
                            #u_write
                            saturated.cast::<[u8; #kc]>().write(out.saturated.map(u8::from));
                        }
                        OK
                    }
                    Err(e) => error_code(e),
                }
            },
        }
    }

    /// `reset`: `z = 0`.
    fn reset(&self) -> Function {
        Function {
            name: "reset",
            params: vec![("ctl", Ty::Ctl)],
            doc: vec!["Forgets the integral state (z = 0).".into()],
            body: quote! {
                if ctl.is_null() {
                    return ERR_NULL;
                }
                __nhpid_comment!("SAFETY: not null (checked); initialised by `init` (the caller's contract).");
                unsafe {
                    (*ctl.cast::<Controller>()).reset();
                }
                OK
            },
        }
    }

    /// `set_param`: a parameter or gain by its NUL-terminated spec name.
    fn set_param(&self) -> Function {
        let p = self.macro_prefix();
        Function {
            name: "set_param",
            params: vec![
                ("ctl", Ty::Ctl),
                ("name", Ty::ConstCharPtr),
                ("value", Ty::Real),
            ],
            doc: {
                let mut doc = vec![format!(
                    "Sets a parameter or gain by its spec name (the names: {p}PARAM_NAMES)."
                )];
                if !self.limit_params.is_empty() {
                    doc.push(format!(
                        "A limit that reads {} is re-evaluated with the new value (as `nhpid",
                        self.limit_params.join(" or ")
                    ));
                    doc.push(format!(
                        "simulate --set` does); {p}ERR_INVALID_PARAM, nothing changed, when one would"
                    ));
                    doc.push("be negative or not finite.".into());
                }
                doc
            },
            body: quote! {
                if ctl.is_null() || name.is_null() {
                    return ERR_NULL;
                }
                __nhpid_comment!("SAFETY: not null (checked); by the caller's contract `ctl` was initialised by");
                __nhpid_comment!("`init` and `name` is a NUL-terminated string.");
                let (c, name) = unsafe { (&mut *ctl.cast::<Controller>(), core::ffi::CStr::from_ptr(name)) };
                let Ok(name) = name.to_str() else {
                    return ERR_UNKNOWN_PARAM;
                };
                status(c.set_param(name, value))
            },
        }
    }

    /// `set_limit`: one command's limit by index.
    fn set_limit(&self) -> Function {
        let p = self.macro_prefix();
        Function {
            name: "set_limit",
            params: vec![("ctl", Ty::Ctl), ("index", Ty::Size), ("value", Ty::Real)],
            doc: vec![
                format!(
                    "Sets the limit of command `index` (< {p}COMMANDS, in the order of {p}LIMIT_NAMES):"
                ),
                "|command| <= value, value > 0 (INFINITY: none).".into(),
            ],
            body: quote! {
                if ctl.is_null() {
                    return ERR_NULL;
                }
                __nhpid_comment!("SAFETY: not null (checked); initialised by `init` (the caller's contract).");
                let c = unsafe { &mut *ctl.cast::<Controller>() };
                let mut limits = *c.limits();
                let Some(slot) = limits.get_mut(index) else {
                    return ERR_INVALID_PARAM;
                };
                *slot = value;
                status(c.set_limits(limits))
            },
        }
    }

    /// The Rust module of the C ABI, placed after the controller's module.
    pub fn rust_tokens(&self) -> TokenStream {
        let module = ident(&format!("{}_c_api", self.module));
        let controller_mod = ident(&format!("{}_controller", self.module));
        let ty = ident(&self.type_name);
        let len = Literal::usize_unsuffixed(self.storage_len);
        let real = &self.rust_real;
        let (n, cl, k, kc) = (
            Literal::usize_unsuffixed(self.dim),
            Literal::usize_unsuffixed(self.config_len),
            Literal::usize_unsuffixed(self.inputs),
            Literal::usize_unsuffixed(self.commands),
        );
        let codes = ERRORS.iter().map(|(name, _, code, doc)| {
            let id = ident(name);
            let doc = format!(" {}{}.", doc[..1].to_uppercase(), &doc[1..]);
            let code = Literal::i32_unsuffixed(*code);
            quote!(#[doc = #doc] pub const #id: i32 = #code;)
        });
        let arms = ERRORS.iter().filter_map(|(name, variant, _, _)| {
            let variant = ident((*variant)?);
            let id = ident(name);
            Some(quote!(ControlError::#variant { .. } => #id,))
        });
        let functions = self.functions().into_iter().map(|f| {
            let symbol = ident(&format!("{}{}", self.prefix, f.name));
            let params = f.params.iter().map(|(name, ty)| {
                let name = ident(name);
                let ty = ty.rust(&self.rust_real);
                quote!(#name: #ty)
            });
            let doc = f.doc.iter().map(|l| {
                let l = format!(" {l}");
                quote!(#[doc = #l])
            });
            let body = f.body;
            quote! {
                #(#doc)*
                ///
                /// # Safety
                ///
                /// Every pointer is NULL (refused with `ERR_NULL`) or valid for the access the
                /// header states; `ctl` points to a controller's storage, initialised by `init`
                /// before any other call.
                #[unsafe(no_mangle)]
                pub unsafe extern "C" fn #symbol(#(#params),*) -> i32 {
                    #body
                }
            }
        });
        let doc = format!(
            " The C ABI of [`{ty}`] (symbols `{}*`, declared by the header `nhpid generate --c-api` writes).",
            self.prefix
        );
        quote! {
            #[doc = #doc]
            pub mod #module {
                use super::#controller_mod::{ControlError, #ty as Controller};

                /// The storage the C side declares (`PREFIX_ctl`): opaque reals.
                #[repr(C)]
                pub struct CtlStorage {
                    _opaque: [#real; #len],
                }

                __nhpid_comment!("The header's storage holds the controller, and its sizes are the controller's.");
                const _: () = assert!(
                    core::mem::size_of::<Controller>() <= core::mem::size_of::<CtlStorage>()
                        && core::mem::align_of::<Controller>() <= core::mem::align_of::<CtlStorage>()
                );
                const _: () = assert!(
                    Controller::CONFIG_LEN == #cl
                        && Controller::DIM == #n
                        && Controller::INPUT_NAMES.len() == #k
                        && Controller::LIMITS.len() == #kc
                );

                /// Success.
                pub const OK: i32 = 0;
                #(#codes)*

                /// The C return code of an error.
                pub fn error_code(e: ControlError) -> i32 {
                    match e {
                        #(#arms)*
                    }
                }

                /// `OK` or the code of the error.
                fn status(r: Result<(), ControlError>) -> i32 {
                    match r {
                        Ok(()) => OK,
                        Err(e) => error_code(e),
                    }
                }

                #(#functions)*
            }
        }
    }

    /// The C header (C99 and C++), from the same description as [`rust_tokens`](Self::rust_tokens).
    pub fn header(&self, spec_label: &str) -> String {
        use std::fmt::Write as _;
        let p = self.macro_prefix();
        let s = &self.prefix;
        let real = self.real;
        let guard = format!("{p}CTL_H");
        let list = |v: &[String]| {
            if v.is_empty() {
                "{ 0 }".to_string()
            } else {
                let items: Vec<String> = v.iter().map(|n| format!("\"{n}\"")).collect();
                format!("{{ {} }}", items.join(", "))
            }
        };
        let limit_names = if self.inputs > 0 {
            &self.input_names
        } else {
            &self.v_names
        };
        let mut h = String::new();
        let w = &mut h;
        let command = if self.real == "float" {
            "nhpid generate --controller --float f32 --c-api"
        } else {
            "nhpid generate --controller --c-api"
        };
        let _ = writeln!(
            w,
            "{}",
            crate::print::header(spec_label, command).trim_end()
        );
        let _ = writeln!(
            w,
            "//\n// The C ABI of the standalone controller `{}`: link the staticlib built from the\n// Rust file generated next to this header (its one dependency:\n//     {}\n// ).",
            self.type_name,
            crate::controller::NALGEBRA_REQUIREMENT
        );
        let _ = writeln!(w, "#ifndef {guard}\n#define {guard}\n");
        let _ = writeln!(w, "#include <stddef.h>\n#include <stdint.h>\n");
        let _ = writeln!(w, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
        let _ = writeln!(w, "/* Length of the configuration array q. */");
        let _ = writeln!(w, "#define {p}CONFIG_LEN {}", self.config_len);
        let _ = writeln!(w, "/* Dimension n: length of v and gamma. */");
        let _ = writeln!(w, "#define {p}DIM {}", self.dim);
        let _ = writeln!(w, "/* Actuator inputs: length of u. */");
        let _ = writeln!(w, "#define {p}INPUTS {}", self.inputs);
        let _ = writeln!(
            w,
            "/* Limited commands: length of saturated (the inputs, or without inputs the force components). */"
        );
        let _ = writeln!(w, "#define {p}COMMANDS {}", self.commands);
        let _ = writeln!(w, "/* Settable parameters and gains. */");
        let _ = writeln!(w, "#define {p}PARAMS {}\n", self.param_names.len());
        let _ = writeln!(
            w,
            "/* Slot names, as initialisers: static const char *const names[] = {p}Q_NAMES; */"
        );
        for (i, n) in self.q_names.iter().enumerate() {
            let _ = writeln!(w, "/*   q[{i}]: {n} */");
        }
        let _ = writeln!(w, "#define {p}Q_NAMES {}", list(&self.q_names));
        for (i, n) in self.v_names.iter().enumerate() {
            let _ = writeln!(w, "/*   v[{i}]: {n} */");
        }
        let _ = writeln!(w, "#define {p}V_NAMES {}", list(&self.v_names));
        let _ = writeln!(w, "#define {p}INPUT_NAMES {}", list(&self.input_names));
        let _ = writeln!(w, "#define {p}LIMIT_NAMES {}", list(limit_names));
        let _ = writeln!(w, "#define {p}PARAM_NAMES {}\n", list(&self.param_names));
        let _ = writeln!(w, "/* Return codes. */");
        let _ = writeln!(w, "#define {p}OK 0");
        for (name, _, code, doc) in ERRORS {
            let _ = writeln!(w, "#define {p}{name} ({code}) /* {doc} */");
        }
        let _ = writeln!(
            w,
            "\n/* The controller, in storage the caller provides (static, stack or a struct member). */"
        );
        let _ = writeln!(
            w,
            "typedef struct {{ {real} _opaque[{}]; }} {s}ctl;\n",
            self.storage_len
        );
        for f in self.functions() {
            for l in &f.doc {
                let _ = writeln!(w, "/* {l} */");
            }
            let params: Vec<String> = f
                .params
                .iter()
                .map(|(name, ty)| format!("{}{name}", ty.c(real, s)))
                .collect();
            let _ = writeln!(w, "int32_t {s}{}({});\n", f.name, params.join(", "));
        }
        let _ = writeln!(w, "#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {guard} */");
        h
    }
}
