//! The standalone controller: what a robot runs, without the simulator.
//!
//! One module per spec holding the parameters and gains, the model blocks the controller needs
//! (the sampled-data update, the PID law, the metric for anti-windup, `A(q)` and `V(q)` for
//! monitoring, the actuator map when the spec has inputs) and a `Controller` type whose `update`
//! is called once per sample. Its only dependency is `nalgebra` without default features and with
//! its `libm` feature: `#![no_std]`, no heap, no panics (every failure is a `ControlError`).
//!
//! The blocks are the same methods the simulation module has, printed by the same block emitter
//! and retyped ([`Retype`]) for the controller's error type and, optionally, `f32`.

use crate::block::{BlockCode, doc_lines, emit_block};
use crate::expr::ident;
use crate::layout::SystemNames;
use crate::retype::Retype;
use nhpid_model::{BlockKind, Model, ModelError, ModelOptions};
use nhpid_spec::Diagnostic;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The floating-point type of a standalone controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Float {
    /// Double precision (the default, and the simulator's).
    #[default]
    F64,
    /// Single precision, for microcontrollers with a single-precision FPU.
    F32,
}

impl Float {
    /// The Rust type name.
    pub fn name(self) -> &'static str {
        match self {
            Float::F64 => "f64",
            Float::F32 => "f32",
        }
    }
}

impl std::str::FromStr for Float {
    type Err = String;
    fn from_str(s: &str) -> Result<Float, String> {
        match s {
            "f64" => Ok(Float::F64),
            "f32" => Ok(Float::F32),
            other => Err(format!(
                "unknown float type `{other}` (expected f64 or f32)"
            )),
        }
    }
}

/// Options of [`generate_controller`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerOptions {
    /// The scalar type of the controller's arithmetic (`f64`, or `f32` for small targets).
    pub float: Float,
    /// How the model behind the control law is built (route, parameters).
    pub model: ModelOptions,
}

/// The nalgebra requirement the `@generated` header states (the workspace's nalgebra version).
pub const NALGEBRA_REQUIREMENT: &str =
    r#"nalgebra = { version = "0.35", default-features = false, features = ["libm"] }"#;

/// The committed standalone controllers: spec and file, relative to the workspace root (the
/// `regenerate` example writes them; a test checks they are current).
pub const SHIPPED_CONTROLLERS: &[(&str, &str)] = &[
    (
        "specs/unicycle.nhpid",
        "examples/generated/unicycle_controller.rs",
    ),
    (
        "specs/diffdrive.nhpid",
        "examples/generated/diffdrive_controller.rs",
    ),
    (
        "specs/diffdrive_wheels.nhpid",
        "examples/generated/diffdrive_wheels_controller.rs",
    ),
];

/// The blocks a controller carries, in file order.
const CONTROLLER_BLOCKS: [BlockKind; 7] = [
    BlockKind::Metric,
    BlockKind::Constraints,
    BlockKind::ProjectionFactor,
    BlockKind::Pid,
    BlockKind::Actuation,
    BlockKind::Morse,
    BlockKind::ControllerStep,
];

/// Generates the standalone controller of the spec `src` (labelled `spec_label` in the header).
///
/// ```
/// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
/// let opts = nhpid_emit::ControllerOptions::default();
/// let g = nhpid_emit::generate_controller(&src, "specs/unicycle.nhpid", &opts).unwrap();
/// assert!(g.code.contains("pub struct UnicycleController {"));
/// assert!(!g.code.contains("std::"), "no std paths");
/// ```
pub fn generate_controller(
    src: &str,
    spec_label: &str,
    options: &ControllerOptions,
) -> Result<crate::Generated, Vec<Diagnostic>> {
    let checked = nhpid_spec::load(src)?;
    let model = Model::new(&checked.system, &options.model)?;
    let mut warnings = checked.warnings;
    warnings.extend(model.warnings().iter().cloned());
    let (code, stats) = generate_controller_model(&model, spec_label, options.float)?;
    Ok(crate::Generated {
        code,
        warnings,
        stats,
    })
}

/// [`generate_controller`] from an already built model.
pub fn generate_controller_model(
    model: &Model,
    spec_label: &str,
    float: Float,
) -> Result<(String, crate::Stats), Vec<Diagnostic>> {
    controller_source(model, spec_label, float, TokenStream::new())
}

/// The controller with its C ABI (`extern "C"` functions, symbols `prefix_*`; `prefix` defaults
/// to the system name in lower case) and the C header declaring them.
pub fn generate_controller_c_api(
    model: &Model,
    spec_label: &str,
    float: Float,
    prefix: Option<&str>,
) -> Result<(String, String, crate::Stats), Vec<Diagnostic>> {
    let api = crate::c_api::CApi::new(model, float, prefix);
    let (code, stats) = controller_source(model, spec_label, float, api.rust_tokens())?;
    // The `@generated` line names the command that regenerates the file: add the flag.
    let (first, rest) = code.split_once('\n').unwrap_or((&code, ""));
    let first = first.replacen("`.", " --c-api`.", 1);
    Ok((format!("{first}\n{rest}"), api.header(spec_label), stats))
}

/// The controller's file, `extra` items after its module.
fn controller_source(
    model: &Model,
    spec_label: &str,
    float: Float,
    extra: TokenStream,
) -> Result<(String, crate::Stats), Vec<Diagnostic>> {
    let names = SystemNames::new(model);
    let symbolic = |e: nhpid_sym::SymError| {
        vec![
            ModelError::Symbolic {
                what: "the generated controller".into(),
                message: e.to_string(),
                span: model.system().name_span,
            }
            .to_diagnostic(),
        ]
    };
    let retype = Retype {
        single_precision: float == Float::F32,
        control_error: true,
    };
    let mut blocks: Vec<(BlockKind, BlockCode)> = Vec::new();
    for kind in CONTROLLER_BLOCKS {
        let Some(block) = model.block(kind) else {
            continue;
        };
        let code = emit_block(model, &names, block).map_err(symbolic)?;
        blocks.push((kind, code));
    }
    let mut tokens = module_tokens(model, float, &names, spec_label, &blocks);
    tokens.extend(extra);
    let methods: Vec<&str> = blocks.iter().map(|(_, c)| c.text.as_str()).collect();
    let skeleton = crate::print::to_source_retyped(tokens, &methods, spec_label, retype);
    let code = with_requirements(&skeleton);
    let stats = crate::Stats::new(model, &code, &blocks);
    Ok((code, stats))
}

/// The header's second paragraph: what the file needs.
fn with_requirements(code: &str) -> String {
    let (first, rest) = code.split_once('\n').unwrap_or((code, ""));
    format!(
        "{first}\n//\n// A standalone controller: `#![no_std]`, no heap, no panics. Its one dependency:\n//     {NALGEBRA_REQUIREMENT}\n{rest}"
    )
}

fn module_tokens(
    model: &Model,
    float: Float,
    names: &SystemNames,
    spec_label: &str,
    blocks: &[(BlockKind, BlockCode)],
) -> TokenStream {
    let sys = model.system();
    let n = model.dim();
    let cl = model.syms().config.len();
    let nl = Literal::usize_unsuffixed(n);
    let cll = Literal::usize_unsuffixed(cl);
    let ty = ident(&format!("{}Controller", names.type_name));
    let module = ident(&format!("{}_controller", names.module));
    let fallible = |k: BlockKind| blocks.iter().any(|(b, c)| *b == k && c.fallible);
    let try_ = |k: BlockKind| if fallible(k) { quote!(?) } else { quote!() };
    let any_factor = blocks.iter().any(|(_, c)| c.fallible);

    // Fixed parameters (`option parameters = fixed;`) are constants in the blocks, not fields.
    let crate::layout::StructParts {
        fields,
        docs: field_docs,
        defaults,
        gains: [kp, kd, ki],
    } = names.struct_parts(sys);
    let (all_names, all_fields) = names.settable();
    let np = Literal::usize_unsuffixed(all_names.len());
    // The spec's rules, one definition: a gain obeys `nhpid_spec::rules` (as `--set` does).
    let set_arms =
        all_names
            .iter()
            .zip(&all_fields)
            .map(|(n, f)| match nhpid_spec::rules::gain_bound(n) {
                Some(nhpid_spec::rules::GainBound::Positive) => quote! {
                    #n if value > 0.0 => &mut #f,
                    #n => return Err(ControlError::InvalidParam { name: #n }),
                },
                Some(nhpid_spec::rules::GainBound::NonNegative) => quote! {
                    #n if value >= 0.0 => &mut #f,
                    #n => return Err(ControlError::InvalidParam { name: #n }),
                },
                None => quote!(#n => &mut #f,),
            });
    let (every_name, every_value) = names.all_params();
    let get_arms = every_name
        .iter()
        .zip(&every_value)
        .map(|(n, f)| quote!(#n => #f,));

    let methods = (0..blocks.len()).map(|i| {
        let i = Literal::usize_unsuffixed(i);
        quote!(__nhpid_block!(#i);)
    });

    let struct_doc = doc_lines(&[
        format!(
            "The geometric PID controller of `{}` (`{spec_label}`), for a fixed-rate loop.",
            names.type_name
        ),
        String::new(),
        "Call [`update`](Self::update) once per sample with the measured configuration and frame \
         velocities; it returns the control and advances the integral state `z` over the sample \
         period."
            .into(),
        "`Default` takes the spec's parameters and gains; change them through the public fields \
         or [`set_param`](Self::set_param)."
            .into(),
    ]);

    let layout = sys.slot_layout();
    let layout_doc = doc_lines(&crate::layout::slot_doc_lines(&layout));
    let q_names = layout.q.iter().map(|s| s.name.as_str());
    let v_names = layout.v.iter().map(|s| s.name.as_str());
    let metric_try = try_(BlockKind::Metric);
    let step_try = try_(BlockKind::ControllerStep);
    // A tracking controller reads the reference's clock `t` (seconds) at every sample.
    let tracking = model.tracking().is_some();
    let (t_param, t_arg, t_check, update_doc) = if tracking {
        (
            quote!(t: f64,),
            quote!(, t),
            quote! {
                if !t.is_finite() {
                    return Err(ControlError::InvalidInput { what: "t" });
                }
            },
            doc_lines(&[
                "One sample: the control for the measured configuration `q` and frame velocities"
                    .into(),
                "`v` at the time `t` of the reference `g_r(t)` (seconds, the spec's clock), then `z`"
                    .into(),
                "advanced over the sample period `dt` (seconds).".into(),
            ]),
        )
    } else {
        (
            quote!(),
            quote!(),
            quote!(),
            doc_lines(&[
                "One sample: the control for the measured configuration `q` and frame velocities"
                    .into(),
                "`v`, then `z` advanced over the sample period `dt` (seconds).".into(),
            ]),
        )
    };
    let k = model.syms().actuators.len();
    let kl = Literal::usize_unsuffixed(k);
    let (step_pattern, output_u) = if k > 0 {
        (
            quote!((gamma, u, z_next)),
            quote! {
                /// The actuator commands `u` (in the order of `INPUT_NAMES`), with
                /// `P_{D*}(Σ u_i b_i) = P_{D*} γ` before saturation, clipped to the limits.
                pub u: [f64; #kl],
            },
        )
    } else {
        (quote!((gamma, z_next)), quote!())
    };
    // A fallible block checks its outputs itself; otherwise check them here.
    let step_check = if fallible(BlockKind::ControllerStep) {
        quote!()
    } else {
        let u_part = if k > 0 {
            quote!(u.as_slice(),)
        } else {
            quote!()
        };
        quote!(finite("controller_step", &[gamma.as_slice(), #u_part z_next.as_slice()])?;)
    };
    let input_names = sys.inputs.iter().map(|i| i.name.as_str());
    // The commands the limits bound: the inputs, or without them the force components.
    let kc = if k > 0 { k } else { n };
    let kcl = Literal::usize_unsuffixed(kc);
    let spec_limits: Vec<TokenStream> = if k > 0 {
        sys.inputs
            .iter()
            .map(|i| match &i.limit {
                Some(l) => crate::expr::float_lit(l.value),
                None => quote!(f64::INFINITY),
            })
            .collect()
    } else {
        vec![quote!(f64::INFINITY); n]
    };
    let (commands, step_next, step_held, output_commands) = if k > 0 {
        (
            quote!(u),
            quote!((_, c_next, _)),
            quote!((_, _, z_p)),
            quote!(gamma: gamma.into(), u: commands),
        )
    } else {
        (
            quote!(gamma),
            quote!((c_next, _)),
            quote!((_, z_p)),
            quote!(gamma: commands),
        )
    };
    let with_limits_doc = doc_lines(&[
        format!(
            "With actuator limits `|c_i| ≤ limits[i]` on {} (in the order of `LIMITS`, and",
            if k > 0 {
                "the actuator commands `u`"
            } else {
                "the force components `γ` (the spec has no `input` items)"
            }
        ),
        "`f64::INFINITY`: none), replacing the spec's.".into(),
    ]);

    let lu_helpers = if any_factor {
        quote! {
            /// An LU factorisation of a `K × K` matrix.
            type Lu<const K: usize> = LU<f64, Const<K>, Const<K>>;

            /// LU with partial pivoting; a pivot below `PIVOT_TOLERANCE` of the largest entry
            /// means singular.
            fn lu<const K: usize>(m: SMatrix<f64, K, K>, what: &'static str) -> Result<Lu<K>, ControlError>
            where
                Const<K>: DimMin<Const<K>, Output = Const<K>>,
            {
                let scale = m.amax().max(f64::MIN_POSITIVE);
                let lu = m.lu();
                if lu.u().diagonal().iter().all(|p| p.abs() > PIVOT_TOLERANCE * scale) {
                    Ok(lu)
                } else {
                    Err(ControlError::Singular { what })
                }
            }

            /// `M⁻¹ b` with a factorisation from [`lu`].
            fn solve<const K: usize>(lu: &Lu<K>, b: [f64; K], what: &'static str) -> Result<SVector<f64, K>, ControlError>
            where
                Const<K>: DimMin<Const<K>, Output = Const<K>>,
            {
                let mut x = SVector::<f64, K>::from(b);
                if lu.solve_mut(&mut x) {
                    Ok(x)
                } else {
                    Err(ControlError::Singular { what })
                }
            }
        }
    } else {
        quote!()
    };
    // Only where a block calls it, so controllers without rotating references stay as they were.
    let stumpff_helper = if blocks.iter().any(|(_, c)| c.text.contains("stumpff(")) {
        crate::helpers::STUMPFF
            .parse::<TokenStream>()
            .expect("the helper's source is valid tokens")
    } else {
        quote!()
    };
    let saturation_helpers = crate::helpers::SATURATION
        .parse::<TokenStream>()
        .expect("the helpers' source is valid tokens");
    let lu_use = if any_factor {
        quote!(
            use nalgebra::{Const, DimMin, linalg::LU};
        )
    } else {
        quote!()
    };

    let body = quote! {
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

        /// What one update returns.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Output {
            /// The control force `γ` (frame components of a covector).
            pub gamma: [f64; #nl],
            #output_u
            /// Which commands were clipped at their limits this sample (in the order of
            /// `LIMITS`); while one is and the integral step would drive it further, `z` is held.
            pub saturated: [bool; #kcl],
        }

        #struct_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #ty {
            #(#field_docs #fields: f64,)*
            /// Proportional gain `k_p`.
            kp: f64,
            /// Derivative gain `k_d`.
            kd: f64,
            /// Integral gain `k_i`.
            ki: f64,
            /// The largest metric norm `|z|_G = √(zᵀ G z)` the integral state may reach
            /// (`None`, the default: no bound).
            z_limit: Option<f64>,
            /// Actuator limits `|c_i| ≤ limits[i]` (infinite: none).
            limits: [f64; #kcl],
            /// The integral state `z` (frame components, in D).
            z: [f64; #nl],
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

        impl #ty {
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
            pub const LIMITS: [f64; #kcl] = [#(#spec_limits),*];
            /// Parameter names as [`set_param`](Self::set_param) knows them: the spec's, then the gains.
            pub const PARAMS: [&'static str; #np] = [#(#all_names),*];

            /// The controller with the spec's values (as `Default`).
            pub fn new() -> Self {
                Self::default()
            }

            #update_doc
            ///
            #layout_doc
            ///
            /// Scheme (the `controller_step` block): `z_p = P_D(q) z` (the held `z` was advanced
            /// at the previous configuration; the G-orthogonal projection puts it back in `D(q)`),
            /// `γ = PID(q, v, z_p)`, then `z ← z_p + dt·ż(q, v, z_p)` (explicit Euler, first order
            /// like the zero-order hold that applies `γ`), clamped to `z_limit` in the metric norm
            /// when one is set.
            ///
            /// Saturation (conditional integration): each of the commands is clipped to its
            /// limit; when a clipped command would be driven further by the integral step (the
            /// commands with the advanced `z` at the same `(q, v)` are further out), `z` is held at
            /// `z_p`, which lies in `D(q)`, so `A(q) z = 0` holds as after a full step.
            ///
            /// # Errors
            ///
            /// [`ControlError`] for non-finite inputs, `dt ≤ 0`, a singular matrix or a
            /// non-finite result (`z` included: an `Ok` update never leaves a non-finite `z`),
            /// and `z` is then unchanged.
            pub fn update(&mut self, q: &[f64; #cll], v: &[f64; #nl], #t_param dt: f64) -> Result<Output, ControlError> {
                if !q.iter().all(|x| x.is_finite()) {
                    return Err(ControlError::InvalidInput { what: "q" });
                }
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(ControlError::InvalidInput { what: "v" });
                }
                #t_check
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(ControlError::InvalidInput { what: "dt" });
                }
                let #step_pattern = self.controller_step(q, v, &self.z, dt #t_arg) #step_try;
                #step_check
                let mut commands: [f64; #kcl] = #commands.into();
                let mut z_next: [f64; #nl] = z_next.into();
                let mut saturated_now = [false; #kcl];
                if saturated(&commands, &self.limits, &mut saturated_now) {
                    let #step_next = self.controller_step(q, v, &z_next, dt #t_arg) #step_try;
                    if winds_up(&commands, c_next.as_slice(), &saturated_now) {
                        let #step_held = self.controller_step(q, v, &self.z, 0.0 #t_arg) #step_try;
                        z_next = z_p.into();
                    }
                    clip(&mut commands, &self.limits);
                }
                let z_next = self.clamp(q, z_next)?;
                if !z_next.iter().all(|x| x.is_finite()) {
                    return Err(ControlError::NonFinite { what: "z" });
                }
                self.z = z_next;
                Ok(Output { #output_commands, saturated: saturated_now })
            }

            /// With `|z|_G` held at most `limit` (positive; infinite: no bound).
            ///
            /// # Errors
            ///
            /// `InvalidParam` for a limit that is not positive (zero, negative, NaN).
            pub fn with_z_limit(self, limit: f64) -> Result<Self, ControlError> {
                if !(limit > 0.0) {
                    return Err(ControlError::InvalidParam { name: "z_limit" });
                }
                Ok(#ty { z_limit: Some(limit), ..self })
            }

            #with_limits_doc
            ///
            /// # Errors
            ///
            /// `InvalidParam` for a limit that is not positive (zero, negative, NaN).
            pub fn with_limits(mut self, limits: [f64; #kcl]) -> Result<Self, ControlError> {
                self.set_limits(limits)?;
                Ok(self)
            }

            /// Sets the actuator limits (see [`with_limits`](Self::with_limits)).
            ///
            /// # Errors
            ///
            /// `InvalidParam` for a limit that is not positive; the limits are then unchanged.
            pub fn set_limits(&mut self, limits: [f64; #kcl]) -> Result<(), ControlError> {
                if !limits.iter().all(|l| *l > 0.0) {
                    return Err(ControlError::InvalidParam { name: "limits" });
                }
                self.limits = limits;
                Ok(())
            }

            /// The actuator limits in force.
            pub fn limits(&self) -> &[f64; #kcl] {
                &self.limits
            }

            /// Forgets the integral state (`z = 0`).
            pub fn reset(&mut self) {
                self.z = [0.0; #nl];
            }

            /// The integral state `z`.
            pub fn z(&self) -> &[f64; #nl] {
                &self.z
            }

            /// Sets the integral state (for example after a restart).
            ///
            /// # Errors
            ///
            /// `InvalidInput` when an entry is not finite.
            pub fn set_z(&mut self, z: [f64; #nl]) -> Result<(), ControlError> {
                if !z.iter().all(|x| x.is_finite()) {
                    return Err(ControlError::InvalidInput { what: "z" });
                }
                self.z = z;
                Ok(())
            }

            /// The value of a parameter or gain by its spec name.
            pub fn param(&self, name: &str) -> Option<f64> {
                Some(match name {
                    #(#get_arms)*
                    _ => return None,
                })
            }

            /// Sets a parameter or gain by its spec name.
            ///
            /// # Errors
            ///
            /// `UnknownParam` for a name not in [`PARAMS`](Self::PARAMS), `InvalidInput` for a
            /// value that is not finite, `InvalidParam` for a gain outside the spec's rule
            /// (`kp > 0`, `kd > 0`, `ki ≥ 0`, as for `nhpid simulate --set`). A parameter that
            /// makes the metric indefinite is refused by the next `update` (an error, `z`
            /// unchanged), never turned into a non-finite `z`.
            pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), ControlError> {
                if !value.is_finite() {
                    return Err(ControlError::InvalidInput { what: "parameter value" });
                }
                let slot = match name {
                    #(#set_arms)*
                    _ => return Err(ControlError::UnknownParam),
                };
                *slot = value;
                Ok(())
            }

            /// `z` scaled back to `z_limit` in the metric norm at `q` (unchanged without a limit).
            fn clamp(&self, q: &[f64; #cll], z: [f64; #nl]) -> Result<[f64; #nl], ControlError> {
                let Some(limit) = self.z_limit else {
                    return Ok(z);
                };
                let g = self.metric(q) #metric_try;
                let zv = SVector::from(z);
                // `G` is a 1-vector for a one-dimensional system; `g * zv` is the product either way.
                let norm2 = zv.dot(&(g * zv));
                // Negative only when the parameters make the metric indefinite.
                if !(norm2.is_finite() && norm2 >= 0.0) {
                    return Err(ControlError::NonFinite { what: "|z|_G" });
                }
                let norm = norm2.sqrt();
                if norm <= limit {
                    return Ok(z);
                }
                Ok((zv * (limit / norm)).into())
            }

            #(#methods)*
        }

        /// A matrix from its rows (reads like the matrix it builds).
        #[allow(dead_code)]
        fn rows<const R: usize, const C: usize>(rows: [[f64; C]; R]) -> SMatrix<f64, R, C> {
            SMatrix::from_fn(|i, j| rows[i][j])
        }

        /// `ControlError::NonFinite` unless every value is finite.
        #[allow(dead_code)]
        fn finite(what: &'static str, parts: &[&[f64]]) -> Result<(), ControlError> {
            if parts.iter().all(|p| p.iter().all(|x| x.is_finite())) {
                Ok(())
            } else {
                Err(ControlError::NonFinite { what })
            }
        }

        #lu_helpers

        #stumpff_helper

        #saturation_helpers
    };
    // The simulator's threshold in double precision (about 450 ulp); the same margin in single.
    let tol = match float {
        Float::F64 => quote!(1e-13),
        Float::F32 => quote!(5e-5),
    };
    let pivot = if any_factor {
        quote! {
            /// Relative pivot size below which a factorised matrix counts as singular.
            const PIVOT_TOLERANCE: f64 = #tol;
        }
    } else {
        quote!()
    };
    let mod_doc = format!(
        " The standalone controller of `{}` (`{spec_label}`).",
        names.type_name
    );
    // In rustfmt's order, so the committed file and the expansion agree in layout too.
    let mut exports = [ty.to_string(), "ControlError".into(), "Output".into()];
    exports.sort();
    let exports = exports.iter().map(|e| ident(e));
    // The spec's numbers are exact values, not approximations of π (`approx_constant`).
    quote! {
        #[doc = #mod_doc]
        #[allow(clippy::approx_constant)]
        #[rustfmt::skip]
        pub mod #module {
            #lu_use
            #[allow(unused_imports)]
            use nalgebra::{ComplexField, SMatrix, SVector};

            #pivot

            #body
        }

        #[rustfmt::skip]
        pub use #module::{#(#exports),*};
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::tests::model;

    fn tokens(m: &Model, blocks: &[(BlockKind, BlockCode)]) -> String {
        let names = SystemNames::new(m);
        module_tokens(m, Float::F64, &names, "s.nhpid", blocks).to_string()
    }

    #[test]
    fn the_stumpff_helper_is_carried_only_where_a_block_calls_it() {
        let m = model("unicycle");
        let names = SystemNames::new(&m);
        let mut blocks: Vec<(BlockKind, BlockCode)> = CONTROLLER_BLOCKS
            .iter()
            .filter_map(|&k| m.block(k))
            .map(|b| (b.kind, emit_block(&m, &names, b).unwrap()))
            .collect();
        assert!(!tokens(&m, &blocks).contains("stumpff"));
        blocks[0].1.text.push_str("let c2 = stumpff(2, s);");
        let with = tokens(&m, &blocks);
        assert!(
            with.contains("fn stumpff (k : u32 , s : f64) -> f64"),
            "{with}"
        );
        assert_eq!(with.matches("fn stumpff").count(), 1);
    }
}
