//! The controller module's sections that declare types: the error type, what an update returns,
//! the controller struct with its defaults and constants, and the module around them.

use crate::block::{BlockCode, doc_lines};
use crate::expr::ident;
use crate::layout::SystemNames;
use crate::target::Target;
use nhpid_model::{BlockKind, Model};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

/// One controller on its way to a module: the model, its names, its target and its emitted
/// blocks, with the sizes every section uses.
pub struct ControllerModule<'a> {
    pub model: &'a Model,
    pub names: &'a SystemNames,
    pub spec_label: &'a str,
    pub blocks: &'a [(BlockKind, BlockCode)],
    pub target: Target,
    /// The scalar type (`f64`, `f32`).
    pub real: Ident,
    /// The controller type (`UnicycleController`).
    pub ty: Ident,
    /// Dimension `n`: the length of `v`, `z` and `γ`.
    pub n: Literal,
    /// The length of `q`.
    pub config_len: Literal,
    /// The number of actuator inputs.
    pub inputs: usize,
    /// The commands the limits bound: the inputs, or without them the force components.
    pub commands: Literal,
}

impl<'a> ControllerModule<'a> {
    pub fn new(
        model: &'a Model,
        names: &'a SystemNames,
        spec_label: &'a str,
        blocks: &'a [(BlockKind, BlockCode)],
        target: Target,
    ) -> ControllerModule<'a> {
        let n = model.dim();
        let inputs = model.syms().actuators.len();
        ControllerModule {
            model,
            names,
            spec_label,
            blocks,
            target,
            real: target.real(),
            ty: ident(&format!("{}Controller", names.type_name)),
            n: Literal::usize_unsuffixed(n),
            config_len: Literal::usize_unsuffixed(model.syms().config.len()),
            inputs,
            commands: Literal::usize_unsuffixed(if inputs > 0 { inputs } else { n }),
        }
    }

    /// Whether the method of block `k` returns `Result`.
    pub fn fallible(&self, k: BlockKind) -> bool {
        self.blocks.iter().any(|(b, c)| *b == k && c.fallible)
    }

    /// How a call of block `k`'s method reaches its value: `?` when it returns `Result`.
    pub fn try_(&self, k: BlockKind) -> TokenStream {
        if self.fallible(k) {
            quote!(?)
        } else {
            quote!()
        }
    }

    /// Whether some block factorises (then the LU helpers and the pivot tolerance are needed).
    pub fn factorises(&self) -> bool {
        self.blocks.iter().any(|(_, c)| c.fallible)
    }

    /// Whether the controller is a tracking one (its `update` reads the reference's clock).
    pub fn tracking(&self) -> bool {
        self.model.tracking().is_some()
    }

    /// Why an update fails, and its `Display`.
    pub fn error_type(&self) -> TokenStream {
        quote! {
            /// Why the controller produced no output. The integral state is left unchanged.
            #[derive(Clone, Copy, Debug, PartialEq, Eq)]
            pub enum ControlError {
                /// A matrix the law factorises is singular at this configuration (a metric that
                /// is degenerate on D, constraints that lose rank).
                Singular { what: &'static str },
                /// A result is not finite (an input far outside the model's domain).
                NonFinite { what: &'static str },
                /// An input is not finite, or the sample period is not positive.
                InvalidInput { what: &'static str },
                /// `set_param` was given a name the controller does not have.
                UnknownParam,
                /// A setter was given a value the law cannot use (a gain outside the spec's rule
                /// `kp > 0, kd > 0, ki ≥ 0`, a limit that is not positive, a non-finite value).
                InvalidParam { name: &'static str },
            }

            impl core::fmt::Display for ControlError {
                fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                    match self {
                        ControlError::Singular { what } => write!(f, "the {what} matrix is singular"),
                        ControlError::NonFinite { what } => write!(f, "{what}: a result is not finite"),
                        ControlError::InvalidInput { what } => write!(f, "invalid input `{what}`"),
                        ControlError::UnknownParam => write!(f, "unknown parameter name"),
                        ControlError::InvalidParam { name } => write!(f, "invalid value for `{name}`"),
                    }
                }
            }
        }
    }

    /// What one update returns.
    pub fn output_type(&self) -> TokenStream {
        let (real, nl, kcl) = (&self.real, &self.n, &self.commands);
        let output_u = if self.inputs > 0 {
            let kl = Literal::usize_unsuffixed(self.inputs);
            quote! {
                /// The actuator commands `u` (in the order of `INPUT_NAMES`), with
                /// `P_{D*}(Σ u_i b_i) = P_{D*} γ` before saturation, clipped to the limits.
                pub u: [#real; #kl],
            }
        } else {
            quote!()
        };
        quote! {
            /// What one update returns.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Output {
                /// The control force `γ` (frame components of a covector).
                pub gamma: [#real; #nl],
                #output_u
                /// Which commands were clipped at their limits this sample (in the order of
                /// `LIMITS`); while one is and the integral step would drive it further, `z` is held.
                pub saturated: [bool; #kcl],
            }
        }
    }

    /// The controller struct (parameters, gains, bounds, the integral state) and its `Default`.
    pub fn state_type(&self) -> TokenStream {
        let sys = self.model.system();
        let (real, ty, nl, kcl) = (&self.real, &self.ty, &self.n, &self.commands);
        // Fixed parameters (`option parameters = fixed;`) are constants in the blocks, not fields.
        let crate::layout::StructParts {
            fields,
            docs: field_docs,
            defaults,
            gains: [kp, kd, ki],
        } = self.names.struct_parts(sys);
        let struct_doc = doc_lines(&[
            format!(
                "The geometric PID controller of `{}` (`{}`), for a fixed-rate loop.",
                self.names.type_name, self.spec_label
            ),
            String::new(),
            "Call [`update`](Self::update) once per sample with the measured configuration and \
             frame velocities; it returns the control and advances the integral state `z` over \
             the sample period."
                .into(),
            "`Default` takes the spec's parameters and gains; change them through the public \
             fields or [`set_param`](Self::set_param)."
                .into(),
        ]);
        quote! {
            #struct_doc
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct #ty {
                #(#field_docs #fields: #real,)*
                /// Proportional gain `k_p`.
                kp: #real,
                /// Derivative gain `k_d`.
                kd: #real,
                /// Integral gain `k_i`.
                ki: #real,
                /// The largest metric norm `|z|_G = √(zᵀ G z)` the integral state may reach
                /// (`None`, the default: no bound).
                z_limit: Option<#real>,
                /// Actuator limits `|c_i| ≤ limits[i]` (infinite: none).
                limits: [#real; #kcl],
                /// The integral state `z` (frame components, in D).
                z: [#real; #nl],
            }

            impl Default for #ty {
                /// The spec's parameters, gains and limits, `z = 0`, no bound on `|z|_G`.
                fn default() -> Self {
                    #ty {
                        #(#fields: #defaults,)*
                        kp: #kp,
                        kd: #kd,
                        ki: #ki,
                        z_limit: None,
                        limits: Self::LIMITS,
                        z: [0.0; #nl],
                    }
                }
            }
        }
    }

    /// The associated constants: sizes, slot names, inputs, limits and parameter names.
    pub fn constants(&self) -> TokenStream {
        let sys = self.model.system();
        let (real, nl, cll, kcl) = (&self.real, &self.n, &self.config_len, &self.commands);
        let kl = Literal::usize_unsuffixed(self.inputs);
        let layout = sys.slot_layout();
        let q_names = layout.q.iter().map(|s| s.name.as_str());
        let v_names = layout.v.iter().map(|s| s.name.as_str());
        let input_names = sys.inputs.iter().map(|i| i.name.as_str());
        let (all_names, _) = self.names.settable();
        let np = Literal::usize_unsuffixed(all_names.len());
        let spec_limits: Vec<TokenStream> = if self.inputs > 0 {
            sys.inputs
                .iter()
                .map(|i| match &i.limit {
                    Some(l) => crate::expr::float_lit(l.value),
                    None => quote!(#real::INFINITY),
                })
                .collect()
        } else {
            vec![quote!(#real::INFINITY); self.model.dim()]
        };
        let follow_doc = if self.limits_follow_params() {
            quote! {
                ///
                /// Evaluated at the spec's parameter values: a limit that reads a parameter
                /// follows it through [`set_param`](Self::set_param) ([`limits`](Self::limits)).
            }
        } else {
            quote!()
        };
        quote! {
            /// Dimension `n` of the configuration space (length of `v` and `z`).
            pub const DIM: usize = #nl;
            /// Length of the configuration array `q` (its slots: [`Q_NAMES`](Self::Q_NAMES)).
            pub const CONFIG_LEN: usize = #cll;
            /// The slots of `q`, in factor order (see [`update`](Self::update) for their frames).
            pub const Q_NAMES: [&'static str; #cll] = [#(#q_names),*];
            /// The frame velocities, the slots of `v` and `z` (see [`update`](Self::update)).
            pub const V_NAMES: [&'static str; #nl] = [#(#v_names),*];
            /// The spec's actuator inputs, in the order of `Output::u`.
            pub const INPUT_NAMES: [&'static str; #kl] = [#(#input_names),*];
            /// The spec's limits of the commands (`limit` item; infinite: none), one per input,
            /// or per force component without inputs.
            #follow_doc
            pub const LIMITS: [#real; #kcl] = [#(#spec_limits),*];
            /// Parameter names as [`set_param`](Self::set_param) knows them: the spec's, then the gains.
            pub const PARAMS: [&'static str; #np] = [#(#all_names),*];
        }
    }

    /// The inherent impl: constants, `new`, `update`, the settings, then the block methods
    /// (placeholders `__nhpid_block!(i);`, printed apart).
    pub fn inherent_impl(&self) -> TokenStream {
        let ty = &self.ty;
        let constants = self.constants();
        let update = self.update_method();
        let settings = self.settings();
        let methods = (0..self.blocks.len()).map(|i| {
            let i = Literal::usize_unsuffixed(i);
            quote!(__nhpid_block!(#i);)
        });
        quote! {
            impl #ty {
                #constants

                /// The controller with the spec's values (as `Default`).
                pub fn new() -> Self {
                    Self::default()
                }

                #update

                #settings

                #(#methods)*
            }
        }
    }

    /// The module around `body`, with its imports and constants, and the re-export of its
    /// public types.
    pub fn module(&self, body: TokenStream) -> TokenStream {
        let module = ident(&format!("{}_controller", self.names.module));
        let mod_doc = format!(
            " The standalone controller of `{}` (`{}`).",
            self.names.type_name, self.spec_label
        );
        let lu_use = if self.factorises() {
            quote!(
                use nalgebra::{Const, DimMin, linalg::LU};
            )
        } else {
            quote!()
        };
        let pivot = self.pivot_tolerance();
        // `SMatrix` where a signature, `rows` or the LU helpers name it.
        let smatrix = if self.factorises()
            || self.uses_rows()
            || self.blocks.iter().any(|(_, c)| c.text.contains("SMatrix"))
        {
            quote!(SMatrix,)
        } else {
            quote!()
        };
        let float_methods = "the float methods (`sqrt`, `sin`, …) are `ComplexField`'s (libm) in a \
                             `no_std` build; with `std` they resolve to the inherent ones first";
        // In rustfmt's order, so the committed file and the expansion agree in layout too.
        let mut exports = [self.ty.to_string(), "ControlError".into(), "Output".into()];
        exports.sort();
        let exports = exports.iter().map(|e| ident(e));
        // The spec's numbers are exact values, not approximations of π (`approx_constant`).
        quote! {
            #[doc = #mod_doc]
            #[allow(clippy::approx_constant)]
            #[rustfmt::skip]
            pub mod #module {
                #lu_use
                #[allow(unused_imports, reason = #float_methods)]
                use nalgebra::ComplexField;
                use nalgebra::{#smatrix SVector};

                #pivot

                #body
            }

            #[rustfmt::skip]
            pub use #module::{#(#exports),*};
        }
    }
}
