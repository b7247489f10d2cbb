//! The items of one generated system: the struct with its parameters, the block methods, the
//! `System` impl and the private helpers, all inside one module.

use crate::block::{BlockCode, doc_lines, emit_block};
use crate::expr::{float_lit, ident};
use crate::generate::Threads;
use crate::layout::SystemNames;
use crate::parallel::parallel_map;
use nhpid_model::{BlockKind, Model};
use nhpid_sym::SymError;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// Tokens of the whole module, and the per-block code (for statistics).
pub struct SystemCode {
    pub tokens: TokenStream,
    pub blocks: Vec<(BlockKind, BlockCode)>,
}

pub fn emit_system(
    model: &Model,
    spec_label: &str,
    threads: Threads,
) -> Result<SystemCode, SymError> {
    let names = SystemNames::new(model);
    let sys = &model.system;
    let n = model.dim();
    let m = model.constraint_count();
    let cl = model.syms.config.len();
    let ty = ident(&names.type_name);
    let module = ident(&names.module);

    let emitted: Vec<&nhpid_model::Block> = BlockKind::ALL
        .iter()
        // Christoffel symbols have n³ entries: for tests, through the model's evaluator.
        .filter(|&&k| k != BlockKind::Christoffel)
        .filter_map(|&k| model.block(k))
        .collect();
    let emit = |b: &&nhpid_model::Block| emit_block(model, &names, b).map(|c| (b.kind, c));
    let blocks: Vec<(BlockKind, BlockCode)> = match threads {
        Threads::One => emitted.iter().map(emit).collect::<Result<_, _>>()?,
        Threads::Available => parallel_map(&emitted, emit)
            .into_iter()
            .collect::<Result<_, _>>()?,
    };
    let fallible = |k: BlockKind| blocks.iter().any(|(b, c)| *b == k && c.fallible);
    let any_factor = blocks.iter().any(|(_, c)| c.fallible);

    // The struct.
    let fields = names.param_fields.iter().map(|f| ident(f));
    let field_docs = sys.params.iter().map(|p| {
        let d = format!(
            " Parameter `{}` (spec default `{}`).",
            p.name,
            p.default.to_f64()
        );
        quote!(#[doc = #d])
    });
    let gains = &sys.gains;
    let (kp, kd, ki) = (
        float_lit(gains.kp.to_f64()),
        float_lit(gains.kd.to_f64()),
        float_lit(gains.ki.to_f64()),
    );
    let defaults = sys.params.iter().map(|p| float_lit(p.default.to_f64()));
    let dist: Vec<f64> = if sys.disturbance.len() == n {
        sys.disturbance.clone()
    } else {
        vec![0.0; n]
    };
    let dist_default = if dist.iter().all(|&x| x == 0.0) {
        let nl = Literal::usize_unsuffixed(n);
        quote!([0.0; #nl])
    } else {
        let d = dist.iter().map(|&x| float_lit(x));
        quote!([#(#d),*])
    };
    let fields2 = names.param_fields.iter().map(|f| ident(f));
    let nl = Literal::usize_unsuffixed(n);
    let ml = Literal::usize_unsuffixed(m);
    let cll = Literal::usize_unsuffixed(cl);
    let name_str = &names.type_name;

    let struct_doc = doc_lines(&[
        format!(
            "The `{}` closed loop of `{spec_label}`: a geometric PID controller for a \
             nonholonomic system, with its parameters, gains and constant disturbance.",
            names.type_name
        ),
        String::new(),
        format!(
            "Configuration space {}; {n} frame velocities, {m} constraint{}; projections by the {} route.",
            sys.factors
                .iter()
                .map(|f| format!("`{}: {}`", f.name, f.kind.keyword()))
                .collect::<Vec<_>>()
                .join(" × "),
            if m == 1 { "" } else { "s" },
            model.route.name()
        ),
        "`Default` takes the spec's values; the `with_*` methods change one.".to_string(),
    ]);

    // Setters.
    let mut setters = Vec::new();
    for (f, p) in names.param_fields.iter().zip(&sys.params) {
        let fi = ident(f);
        let with = ident(&format!("with_{f}"));
        let d = format!(" With parameter `{}` set to `{f}`.", p.name);
        setters.push(quote! {
            #[doc = #d]
            pub fn #with(self, #fi: f64) -> Self {
                #ty { #fi, ..self }
            }
        });
    }
    for (g, what) in [
        ("kp", "proportional gain `k_p`"),
        ("kd", "derivative gain `k_d`"),
        ("ki", "integral gain `k_i`"),
    ] {
        let fi = ident(g);
        let with = ident(&format!("with_{g}"));
        let d = format!(" With the {what} set to `{g}`.");
        setters.push(quote! {
            #[doc = #d]
            pub fn #with(self, #fi: f64) -> Self {
                #ty { #fi, ..self }
            }
        });
    }
    setters.push(quote! {
        /// With the constant disturbance covector (frame components) set to `disturbance`.
        pub fn with_disturbance(self, disturbance: [f64; #nl]) -> Self {
            #ty { disturbance, ..self }
        }
    });

    let (all_names, all_fields) = names.settable();
    let np = Literal::usize_unsuffixed(all_names.len());
    let set_arms = all_names
        .iter()
        .zip(&all_fields)
        .map(|(n, f)| quote!(#n => &mut #f,));

    // Placeholders for the methods, which are printed on their own (see `print::to_source`).
    let methods = (0..blocks.len()).map(|i| {
        let i = Literal::usize_unsuffixed(i);
        quote!(__nhpid_block!(#i);)
    });

    // Layout.
    let factor_layouts = sys.factors.iter().map(|f| {
        let name = &f.name;
        // the runtime's kinds are named by their keywords
        let kind = ident(f.kind.keyword());
        let vels = f.velocities.iter();
        quote!(FactorLayout {
            name: #name.into(),
            kind: FactorKind::#kind,
            velocities: vec![#(#vels.into()),*],
        })
    });

    let q_ = quote!(fixed(q)?);
    let v_ = quote!(fixed(v)?);
    let z_ = quote!(fixed(z)?);
    let try_ = |k: BlockKind| if fallible(k) { quote!(?) } else { quote!() };
    let rhs_try = try_(BlockKind::Rhs);
    // Checked after the copy, on the caller's slices: the outputs then stay in registers on the
    // way out (checking the temporaries first cost the unicycle ~15 % of its rhs time).
    let rhs_check = if fallible(BlockKind::Rhs) {
        quote!()
    } else {
        quote!(
            if !v_dot.iter().chain(z_dot.iter()).all(|x| x.is_finite()) {
                return Err(SystemError::NonFinite { what: "rhs" });
            }
        )
    };
    let obs = model.block(BlockKind::Observe).expect("observe block");
    // Vectors here (`γ`, `A v`, `A z`) are never printed as scalars.
    let shape = |name: &str| {
        let o = obs.output(name).expect("observe output");
        if crate::block::is_scalar(o) { 1 } else { 2 }
    };
    let obs_try = try_(BlockKind::Observe);
    let slice = |id: TokenStream, len: usize| {
        if len == 1 {
            quote!(&[#id])
        } else {
            quote!(#id.as_slice())
        }
    };
    let (gl, al) = (shape("gamma"), shape("Av"));
    let obs_parts = [
        quote!(&[morse]),
        quote!(&[kinetic]),
        slice(quote!(gamma), gl),
        slice(quote!(av), al),
        slice(quote!(az), al),
    ];
    let obs_check = if fallible(BlockKind::Observe) {
        quote!()
    } else {
        quote!(finite("observe", &[#(#obs_parts),*])?;)
    };
    let control = if gl == 1 {
        quote!(vec![gamma])
    } else {
        quote!(gamma.as_slice().to_vec())
    };
    let (res_v, res_z) = if al == 1 {
        (quote!(av.abs()), quote!(az.abs()))
    } else {
        (quote!(av.norm()), quote!(az.norm()))
    };
    let lyap_try = try_(BlockKind::Lyapunov);
    let lyap_check = if fallible(BlockKind::Lyapunov) {
        quote!()
    } else {
        quote!(finite("lyapunov", &[&[w]])?;)
    };
    let cons = model
        .block(BlockKind::Constraints)
        .expect("constraints block");
    let a_len = if cons.outputs.iter().all(crate::block::is_scalar) {
        1
    } else {
        2
    };
    let cons_try = if fallible(BlockKind::Constraints) {
        quote!(else { return })
    } else {
        quote!()
    };
    let apply = if a_len == 1 {
        quote!(out[0] = a * w[0];)
    } else {
        quote!(out.copy_from_slice((a * SVector::from(*w)).as_slice());)
    };
    let cons_call = if fallible(BlockKind::Constraints) {
        quote!(let Ok(a) = Self::constraints(self, q) #cons_try;)
    } else {
        quote!(let a = Self::constraints(self, q);)
    };

    let lu_helpers = if any_factor {
        quote! {
            /// An LU factorisation of a `K × K` matrix.
            type Lu<const K: usize> = LU<f64, Const<K>, Const<K>>;

            /// LU with partial pivoting; a pivot below `1e-13` of the largest entry means singular
            /// (the test of the model's tape evaluator).
            fn lu<const K: usize>(m: SMatrix<f64, K, K>, what: &'static str) -> Result<Lu<K>, SystemError>
            where
                Const<K>: DimMin<Const<K>, Output = Const<K>>,
            {
                let scale = m.amax().max(f64::MIN_POSITIVE);
                let lu = m.lu();
                if lu.u().diagonal().iter().all(|p| p.abs() > 1e-13 * scale) {
                    Ok(lu)
                } else {
                    Err(SystemError::Singular { what })
                }
            }

            /// `M⁻¹ b` with a factorisation from [`lu`].
            fn solve<const K: usize>(lu: &Lu<K>, b: [f64; K], what: &'static str) -> Result<SVector<f64, K>, SystemError>
            where
                Const<K>: DimMin<Const<K>, Output = Const<K>>,
            {
                lu.solve(&SVector::from(b)).ok_or(SystemError::Singular { what })
            }
        }
    } else {
        quote!()
    };
    let lu_use = if any_factor {
        quote!(
            use ::nhpid::runtime::nalgebra::{Const, DimMin, linalg::LU};
        )
    } else {
        quote!()
    };

    // The plant alone and the sampled controller, for the runtime's sampled-data loop.
    let k = model.syms.actuators.len();
    let input_names = sys.inputs.iter().map(|i| i.name.as_str());
    let step_try = try_(BlockKind::ControllerStep);
    let plant_try = try_(BlockKind::Plant);
    let (u_pat, u_copy, u_arg, u_param) = if k > 0 {
        (
            quote!(u_,),
            quote!(u.copy_from_slice(u_.as_slice());),
            quote!(, fixed(u)?),
            quote!(u),
        )
    } else {
        // No inputs: the slice is empty and unused.
        (quote!(), quote!(), quote!(), quote!(_u))
    };
    let step_check = if fallible(BlockKind::ControllerStep) {
        quote!()
    } else {
        quote!(finite("controller_step", &[gamma_.as_slice(), z_next_.as_slice()])?;)
    };
    let plant_check = if fallible(BlockKind::Plant) {
        quote!()
    } else {
        quote!(finite("plant", &[v_dot_.as_slice()])?;)
    };
    let potential_override = if sys.potential.is_some() {
        quote! {
            fn potential_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
                let (_, potential) = Self::energy(self, fixed(q)?, &[0.0; #nl]);
                finite("energy", &[&[potential]])?;
                Ok(potential)
            }
        }
    } else {
        quote!()
    };
    let sampled_impl = quote! {
        impl SampledSystem for #ty {
            fn input_names(&self) -> Vec<String> {
                vec![#(#input_names.to_string()),*]
            }

            fn controller_step(&self, q: &[f64], v: &[f64], z: &[f64], h: f64, gamma: &mut [f64], #u_param: &mut [f64], z_next: &mut [f64]) -> Result<(), SystemError> {
                let (gamma_, #u_pat z_next_) = Self::controller_step(self, #q_, #v_, #z_, h) #step_try;
                #step_check
                gamma.copy_from_slice(gamma_.as_slice());
                #u_copy
                z_next.copy_from_slice(z_next_.as_slice());
                Ok(())
            }

            fn plant(&self, q: &[f64], v: &[f64], gamma: &[f64], u: &[f64], v_dot: &mut [f64]) -> Result<(), SystemError> {
                let _ = u;
                let v_dot_ = Self::plant(self, #q_, #v_, fixed(gamma)? #u_arg) #plant_try;
                #plant_check
                v_dot.copy_from_slice(v_dot_.as_slice());
                Ok(())
            }
        }
    };

    let initial_q: Vec<TokenStream> = model
        .system
        .initial
        .config
        .iter()
        .flat_map(|v| match v {
            nhpid_spec::InitialValue::Scalar(x) => vec![*x],
            nhpid_spec::InitialValue::Group(s) => s.clone(),
        })
        .map(crate::expr::float_lit)
        .collect();
    let initial_v: Vec<TokenStream> = model
        .system
        .initial
        .velocity
        .iter()
        .map(|x| crate::expr::float_lit(*x))
        .collect();
    let body = quote! {
        #struct_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #ty {
            #(#field_docs pub #fields: f64,)*
            /// Proportional gain `k_p`.
            pub kp: f64,
            /// Derivative gain `k_d`.
            pub kd: f64,
            /// Integral gain `k_i`.
            pub ki: f64,
            /// Constant disturbance covector on the plant, frame components.
            pub disturbance: [f64; #nl],
        }

        impl Default for #ty {
            /// The spec's parameter defaults and gains, no disturbance unless the spec sets one.
            fn default() -> Self {
                #ty {
                    #(#fields2: #defaults,)*
                    kp: #kp,
                    kd: #kd,
                    ki: #ki,
                    disturbance: #dist_default,
                }
            }
        }

        impl #ty {
            /// Dimension `n` of the configuration space (length of `v` and `z`).
            pub const DIM: usize = #nl;
            /// Number `m` of constraint one-forms.
            pub const CONSTRAINTS: usize = #ml;
            /// Length of the configuration array: scalars, then 9 row-major entries per rotation.
            pub const CONFIG_LEN: usize = #cll;
            /// Parameter names as `System::set_param` knows them: the spec's, then the gains.
            pub const PARAMS: [&'static str; #np] = [#(#all_names),*];

            /// The spec's `initial` state: configuration, frame velocities, and `z = 0`.
            pub fn initial_state() -> ::nhpid::runtime::State {
                ::nhpid::runtime::State {
                    q: vec![#(#initial_q),*],
                    v: vec![#(#initial_v),*],
                    z: vec![0.0; #nl],
                }
            }

            #(#setters)*

            #(#methods)*
        }

        impl System for #ty {
            fn name(&self) -> &str {
                #name_str
            }

            fn layout(&self) -> &Layout {
                static LAYOUT: LazyLock<Layout> = LazyLock::new(state_layout);
                &LAYOUT
            }

            fn params(&self) -> Vec<(String, f64)> {
                let values = [#(#all_fields),*];
                Self::PARAMS.iter().zip(values).map(|(n, x)| (n.to_string(), x)).collect()
            }

            fn set_param(&mut self, name: &str, value: f64) -> Result<(), SystemError> {
                let slot = match name {
                    #(#set_arms)*
                    _ => {
                        return Err(SystemError::UnknownParam {
                            name: name.to_string(),
                            known: Self::PARAMS.join(", "),
                        });
                    }
                };
                *slot = value;
                Ok(())
            }

            fn disturbance(&self) -> Vec<f64> {
                self.disturbance.to_vec()
            }

            fn set_disturbance(&mut self, frame_index: usize, value: f64) {
                self.disturbance[frame_index] = value;
            }

            fn rhs(&self, q: &[f64], v: &[f64], z: &[f64], v_dot: &mut [f64], z_dot: &mut [f64]) -> Result<(), SystemError> {
                let (v_dot_, z_dot_) = Self::rhs(self, #q_, #v_, #z_) #rhs_try;
                v_dot.copy_from_slice(v_dot_.as_slice());
                z_dot.copy_from_slice(z_dot_.as_slice());
                #rhs_check
                Ok(())
            }

            fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
                let (morse, kinetic, gamma, av, az) = Self::observe(self, #q_, #v_, #z_) #obs_try;
                #obs_check
                Ok(Observation {
                    morse,
                    kinetic_energy: kinetic,
                    control: #control,
                    constraint_residual: #res_v,
                    integral_residual: #res_z,
                })
            }

            fn lyapunov(&self, q: &[f64], v: &[f64], z: &[f64], c: &LyapunovConstants) -> Result<f64, SystemError> {
                let w = Self::lyapunov(self, #q_, #v_, #z_, c) #lyap_try;
                #lyap_check
                Ok(w)
            }

            fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
                let (Ok(q), Ok(w)) = (fixed(q), fixed::<#nl>(w)) else {
                    return;
                };
                #cons_call
                #apply
            }

            #potential_override
        }

        #sampled_impl

        /// The factors (in frame order) and the number of constraints.
        fn state_layout() -> Layout {
            Layout::new(vec![#(#factor_layouts),*], #ml)
        }

        /// A slice as a fixed-size array; a wrong length is reported as the interpreter does.
        fn fixed<const K: usize>(x: &[f64]) -> Result<&[f64; K], SystemError> {
            x.try_into().map_err(|_| SystemError::Shape { expected: K, got: x.len() })
        }

        /// A matrix from its rows (reads like the matrix it builds).
        fn rows<const R: usize, const C: usize>(rows: [[f64; C]; R]) -> SMatrix<f64, R, C> {
            SMatrix::from_fn(|i, j| rows[i][j])
        }

        /// `SystemError::NonFinite` unless every value is finite.
        fn finite(what: &'static str, parts: &[&[f64]]) -> Result<(), SystemError> {
            if parts.iter().all(|p| p.iter().all(|x| x.is_finite())) {
                Ok(())
            } else {
                Err(SystemError::NonFinite { what })
            }
        }

        #lu_helpers
    };
    let text = body.to_string();
    let smatrix = if text.contains("SMatrix") {
        quote!(SMatrix,)
    } else {
        quote!()
    };
    let mod_doc = format!(" The `{}` system of `{spec_label}`.", names.type_name);
    let tokens = quote! {
        #[doc = #mod_doc]
        pub mod #module {
            #lu_use
            use ::nhpid::runtime::nalgebra::{#smatrix SVector};
            use ::nhpid::runtime::{FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, SampledSystem, System, SystemError};
            use std::sync::LazyLock;

            #body
        }

        pub use #module::#ty;
    };
    Ok(SystemCode { tokens, blocks })
}
