//! The items of one generated system: the struct with its parameters, the block methods, the
//! `System` and `SampledSystem` impls, and the layout, all inside one module.
//!
//! [`emit_system`] runs in phases on a [`SystemEmitter`]: collect (emit every block's method),
//! then one method per group of items (the struct and its inherent impl, the `System` impl, the
//! `SampledSystem` impl, the module-level helpers), then the module around them.

use crate::block::{BlockCode, doc_lines, emit_block};
use crate::expr::{float_lit, ident};
use crate::generate::Threads;
use crate::layout::{StructParts, SystemNames};
use crate::parallel::parallel_map;
use crate::target::Target;
use nhpid_model::{Block, BlockKind, Model, Step};
use nhpid_sym::SymError;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// Tokens of the whole module, and the per-block code (for statistics).
pub struct SystemCode {
    pub tokens: TokenStream,
    pub blocks: Vec<(BlockKind, BlockCode)>,
}

/// Emits the module of `model`'s system (labelled `spec_label` in docs).
pub fn emit_system(
    model: &Model,
    spec_label: &str,
    threads: Threads,
) -> Result<SystemCode, SymError> {
    let e = SystemEmitter::collect(model, spec_label, threads)?;
    let body = [
        e.struct_items(),
        e.system_impl(),
        e.sampled_impl(),
        e.helpers(),
    ];
    let tokens = e.module(quote!(#(#body)*));
    Ok(SystemCode {
        tokens,
        blocks: e.blocks,
    })
}

/// One system on its way to a module: the model, its names and its emitted blocks.
pub struct SystemEmitter<'a> {
    model: &'a Model,
    names: SystemNames,
    spec_label: &'a str,
    /// The emitted methods, in file order.
    blocks: Vec<(BlockKind, BlockCode)>,
}

/// How a block method's result is reached from a trait method: `?` when it returns `Result`.
fn try_op(fallible: bool) -> TokenStream {
    if fallible { quote!(?) } else { quote!() }
}

impl<'a> SystemEmitter<'a> {
    /// Phase 1, collect: every block's method (Christoffel symbols, with `n³` entries, are left
    /// to the model's evaluator), on `threads`.
    pub fn collect(
        model: &'a Model,
        spec_label: &'a str,
        threads: Threads,
    ) -> Result<SystemEmitter<'a>, SymError> {
        let names = SystemNames::new(model);
        let emitted: Vec<&Block> = BlockKind::ALL
            .iter()
            .filter(|&&k| k != BlockKind::Christoffel)
            .filter_map(|&k| model.block(k))
            .collect();
        let emit =
            |b: &&Block| emit_block(model, &names, b, Target::SIMULATION).map(|c| (b.kind, c));
        let blocks: Vec<(BlockKind, BlockCode)> = match threads {
            Threads::One => emitted.iter().map(emit).collect::<Result<_, _>>()?,
            Threads::Available => parallel_map(&emitted, emit)
                .into_iter()
                .collect::<Result<_, _>>()?,
        };
        Ok(SystemEmitter {
            model,
            names,
            spec_label,
            blocks,
        })
    }

    /// Whether the method of block `k` returns `Result`.
    fn fallible(&self, k: BlockKind) -> bool {
        self.blocks.iter().any(|(b, c)| *b == k && c.fallible)
    }

    fn try_(&self, k: BlockKind) -> TokenStream {
        try_op(self.fallible(k))
    }

    fn ty(&self) -> proc_macro2::Ident {
        ident(&self.names.type_name)
    }

    fn dim(&self) -> Literal {
        Literal::usize_unsuffixed(self.model.dim())
    }

    /// Whether an output of a block the adapters read is a scalar (`f64`) rather than a vector.
    fn scalar(&self, kind: BlockKind, output: &str) -> bool {
        self.model
            .block(kind)
            .and_then(|b| b.output(output))
            .is_some_and(|o| o.scalar)
    }

    /// The struct's doc comment.
    fn struct_doc(&self) -> TokenStream {
        let fixed = self.names.fixed_params.as_ref().map(|values| {
            let each: Vec<String> = self
                .names
                .param_names
                .iter()
                .zip(values)
                .map(|(n, x)| format!("`{n} = {x}`"))
                .collect();
            format!(
                "Parameters compiled in as constants (`option parameters = fixed;`): {}.",
                each.join(", ")
            )
        });
        let (model, sys) = (self.model, self.model.system());
        let (n, m) = (model.dim(), model.constraint_count());
        let space = sys
            .factors
            .iter()
            .map(|f| format!("`{}: {}`", f.name, f.kind.keyword()))
            .collect::<Vec<_>>()
            .join(" × ");
        let mut lines = vec![
            format!(
                "The `{}` closed loop of `{}`: a geometric PID controller for a \
                 nonholonomic system, with its parameters, gains and constant disturbance.",
                self.names.type_name, self.spec_label
            ),
            String::new(),
            format!(
                "Configuration space {space}; {n} frame velocities, {m} constraint{}; projections by the {} route.",
                if m == 1 { "" } else { "s" },
                model.route().name()
            ),
            "`Default` takes the spec's values; the `with_*` methods change one.".to_string(),
        ];
        lines.extend(fixed);
        doc_lines(&lines)
    }

    /// Phase 2: the struct, its `Default`, and its inherent impl (constants, the initial state,
    /// the `with_*` setters and the block methods, whose placeholders `__nhpid_block!(i)` the
    /// printer replaces with their separately printed text).
    pub fn struct_items(&self) -> TokenStream {
        let (sys, names) = (self.model.system(), &self.names);
        let ty = self.ty();
        let nl = self.dim();
        let StructParts {
            fields,
            docs: field_docs,
            defaults,
            gains: [kp, kd, ki],
        } = names.struct_parts(sys);
        let dist_default = self.disturbance_default();
        let struct_doc = self.struct_doc();
        let ml = Literal::usize_unsuffixed(self.model.constraint_count());
        let cll = Literal::usize_unsuffixed(self.model.syms().config.len());
        let (all_names, _) = names.all_params();
        let np = Literal::usize_unsuffixed(all_names.len());
        let fixed_const = if names.params_fixed() {
            let fixed = names.fixed_names();
            let k = Literal::usize_unsuffixed(fixed.len());
            quote! {
                /// The spec's parameters, compiled in as constants (`option parameters = fixed;`):
                /// `System::set_param` refuses them.
                pub const FIXED_PARAMS: [&'static str; #k] = [#(#fixed),*];
            }
        } else {
            quote!()
        };
        let initial_q = sys
            .initial
            .config
            .iter()
            .flat_map(|v| match v {
                nhpid_spec::InitialValue::Scalar(x) => vec![*x],
                nhpid_spec::InitialValue::Group(s) => s.clone(),
            })
            .map(float_lit);
        let initial_v = sys.initial.velocity.iter().map(|x| float_lit(*x));
        let setters = self.setters();
        // Placeholders for the methods, which are printed on their own (see `print::to_source`).
        let methods = (0..self.blocks.len()).map(|i| {
            let i = Literal::usize_unsuffixed(i);
            quote!(__nhpid_block!(#i);)
        });
        let layout = self.model.system().slot_layout();
        let q_names = layout.q.iter().map(|s| s.name.as_str());
        let v_names = layout.v.iter().map(|s| s.name.as_str());
        let input_names = layout.inputs.iter().map(|s| s.name.as_str());
        let kl = Literal::usize_unsuffixed(layout.inputs.len());
        quote! {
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
                        #(#fields: #defaults,)*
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
                /// Length of the configuration array `q` (its slots: [`Q_NAMES`](Self::Q_NAMES)).
                pub const CONFIG_LEN: usize = #cll;
                /// The slots of `q`, in factor order (see `rhs` for their frames).
                pub const Q_NAMES: [&'static str; #cll] = [#(#q_names),*];
                /// The frame velocities, the slots of `v` and `z` (see `rhs`).
                pub const V_NAMES: [&'static str; #nl] = [#(#v_names),*];
                /// The spec's actuator inputs (`input` items), in order.
                pub const INPUT_NAMES: [&'static str; #kl] = [#(#input_names),*];
                /// Parameter names as `System::set_param` knows them: the spec's, then the gains.
                pub const PARAMS: [&'static str; #np] = [#(#all_names),*];
                #fixed_const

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
        }
    }

    /// The spec's disturbance (`[0.0; n]` when it sets none).
    fn disturbance_default(&self) -> TokenStream {
        let n = self.model.dim();
        let dist = &self.model.system().disturbance;
        if dist.len() != n || dist.iter().all(|&x| x == 0.0) {
            let nl = self.dim();
            quote!([0.0; #nl])
        } else {
            let d = dist.iter().map(|&x| float_lit(x));
            quote!([#(#d),*])
        }
    }

    /// `with_*` for each parameter, gain and the disturbance.
    fn setters(&self) -> Vec<TokenStream> {
        let ty = self.ty();
        let nl = self.dim();
        let params = self
            .names
            .param_struct_fields()
            .iter()
            .zip(&self.model.system().params)
            .map(|(f, p)| {
                (
                    f.as_str(),
                    format!(" With parameter `{}` set to `{f}`.", p.name),
                )
            });
        let gains = [
            ("kp", "proportional gain `k_p`"),
            ("kd", "derivative gain `k_d`"),
            ("ki", "integral gain `k_i`"),
        ]
        .map(|(g, what)| (g, format!(" With the {what} set to `{g}`.")));
        let mut setters: Vec<TokenStream> = params
            .chain(gains)
            .map(|(f, d)| {
                let fi = ident(f);
                let with = ident(&format!("with_{f}"));
                quote! {
                    #[doc = #d]
                    pub fn #with(self, #fi: f64) -> Self {
                        #ty { #fi, ..self }
                    }
                }
            })
            .collect();
        setters.push(quote! {
            /// With the constant disturbance covector (frame components) set to `disturbance`.
            pub fn with_disturbance(self, disturbance: [f64; #nl]) -> Self {
                #ty { disturbance, ..self }
            }
        });
        setters
    }

    /// Phase 3: the `System` impl, slices in and out around the typed block methods.
    pub fn system_impl(&self) -> TokenStream {
        let ty = self.ty();
        // A tracking system's blocks take the time last.
        let t_ = if self.model.tracking().is_some() {
            quote!(, t)
        } else {
            quote!()
        };
        let params = self.params_methods();
        let rhs_methods = self.rhs_methods(&t_);
        let observe = self.observe_method(&t_);
        let lyapunov_methods = self.lyapunov_methods(&t_);
        let constraint_apply = self.constraint_apply();
        let potential = self.potential_method();
        quote! {
            impl System for #ty {
                #params

                #rhs_methods

                #observe

                #lyapunov_methods

                #constraint_apply

                #potential
            }
        }
    }

    /// `System::name`, `layout`, the parameters and the disturbance.
    fn params_methods(&self) -> TokenStream {
        let name_str = &self.names.type_name;
        let (_, all_values) = self.names.all_params();
        let (names, fields) = self.names.settable();
        let set_param = if self.names.params_fixed() {
            quote!(set_param(&[#(#names),*], [#(&mut #fields),*], &Self::FIXED_PARAMS, name, value))
        } else {
            quote!(set_param(&Self::PARAMS, [#(&mut #fields),*], &[], name, value))
        };
        quote! {
            fn name(&self) -> &str {
                #name_str
            }

            fn layout(&self) -> &Layout {
                static LAYOUT: LazyLock<Layout> = LazyLock::new(state_layout);
                &LAYOUT
            }

            fn params(&self) -> Vec<(String, f64)> {
                params(&Self::PARAMS, [#(#all_values),*])
            }

            fn set_param(&mut self, name: &str, value: f64) -> Result<(), SystemError> {
                #set_param
            }

            fn disturbance(&self) -> Vec<f64> {
                self.disturbance.to_vec()
            }

            fn set_disturbance(&mut self, frame_index: usize, value: f64) {
                self.disturbance[frame_index] = value;
            }
        }
    }

    /// `System::rhs` (and `rhs_at` and `reference` for a tracking system: the time-free
    /// method is the one at `t = 0`, the trait's documented convention).
    fn rhs_methods(&self, t_: &TokenStream) -> TokenStream {
        let (q_, v_, z_) = (quote!(fixed(q)?), quote!(fixed(v)?), quote!(fixed(z)?));
        let rhs = if self.fallible(BlockKind::Rhs) {
            // The block checked its results.
            quote! {
                let (v_dot_, z_dot_) = Self::rhs(self, #q_, #v_, #z_ #t_)?;
                v_dot.copy_from_slice(v_dot_.as_slice());
                z_dot.copy_from_slice(z_dot_.as_slice());
                Ok(())
            }
        } else {
            quote! {
                let (v_dot_, z_dot_) = Self::rhs(self, #q_, #v_, #z_ #t_);
                copy_checked(v_dot_.as_slice(), z_dot_.as_slice(), v_dot, z_dot)
            }
        };
        if t_.is_empty() {
            return quote! {
                fn rhs(&self, q: &[f64], v: &[f64], z: &[f64], v_dot: &mut [f64], z_dot: &mut [f64]) -> Result<(), SystemError> {
                    #rhs
                }
            };
        }
        let r = self.reference_method();
        quote! {
            fn rhs(&self, q: &[f64], v: &[f64], z: &[f64], v_dot: &mut [f64], z_dot: &mut [f64]) -> Result<(), SystemError> {
                self.rhs_at(0.0, q, v, z, v_dot, z_dot)
            }

            fn rhs_at(&self, t: f64, q: &[f64], v: &[f64], z: &[f64], v_dot: &mut [f64], z_dot: &mut [f64]) -> Result<(), SystemError> {
                #rhs
            }

            #r
        }
    }

    /// `System::lyapunov` (and `lyapunov_at` for a tracking system).
    fn lyapunov_methods(&self, t_: &TokenStream) -> TokenStream {
        let lyap_try = self.try_(BlockKind::Lyapunov);
        let lyap_check = if self.fallible(BlockKind::Lyapunov) {
            quote!()
        } else {
            quote!(finite("lyapunov", &[&[w]])?;)
        };
        let lyapunov = quote! {
            let w = Self::lyapunov(self, fixed(q)?, fixed(v)?, fixed(z)?, c #t_) #lyap_try;
            #lyap_check
            Ok(w)
        };
        if t_.is_empty() {
            return quote! {
                fn lyapunov(&self, q: &[f64], v: &[f64], z: &[f64], c: &LyapunovConstants) -> Result<f64, SystemError> {
                    #lyapunov
                }
            };
        }
        quote! {
            fn lyapunov(&self, q: &[f64], v: &[f64], z: &[f64], c: &LyapunovConstants) -> Result<f64, SystemError> {
                self.lyapunov_at(0.0, q, v, z, c)
            }

            fn lyapunov_at(&self, t: f64, q: &[f64], v: &[f64], z: &[f64], c: &LyapunovConstants) -> Result<f64, SystemError> {
                #lyapunov
            }
        }
    }

    /// `System::potential_energy`, when the spec has a potential.
    fn potential_method(&self) -> TokenStream {
        if self.model.system().potential.is_none() {
            return quote!();
        }
        let nl = self.dim();
        quote! {
            fn potential_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
                let (_, potential) = Self::energy(self, fixed(q)?, &[0.0; #nl]);
                finite("energy", &[&[potential]])?;
                Ok(potential)
            }
        }
    }

    /// `System::observe`: `V`, kinetic energy, `γ` and `A v`, `A z` (the runtime takes the
    /// residuals' norms and checks the values).
    fn observe_method(&self, t_: &TokenStream) -> TokenStream {
        let slice = |id: TokenStream, output: &str| {
            if self.scalar(BlockKind::Observe, output) {
                quote!(&[#id])
            } else {
                quote!(#id.as_slice())
            }
        };
        let gamma = slice(quote!(gamma), "gamma");
        let av = slice(quote!(av), "Av");
        let az = slice(quote!(az), "Az");
        let obs_try = self.try_(BlockKind::Observe);
        let body = quote! {
            let (morse, kinetic, gamma, av, az) = Self::observe(self, fixed(q)?, fixed(v)?, fixed(z)? #t_) #obs_try;
            observation(morse, kinetic, #gamma, #av, #az)
        };
        if t_.is_empty() {
            return quote! {
                fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
                    #body
                }
            };
        }
        quote! {
            fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
                self.observe_at(0.0, q, v, z)
            }

            fn observe_at(&self, t: f64, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
                #body
            }
        }
    }

    /// `System::reference`: `g_r(t)` from the `reference` block, checked finite.
    fn reference_method(&self) -> TokenStream {
        quote! {
            fn reference(&self, t: f64) -> Option<Result<Vec<f64>, SystemError>> {
                let (g_r, _) = Self::reference(self, t);
                Some(finite("reference", &[g_r.as_slice()]).map(|()| g_r.as_slice().to_vec()))
            }
        }
    }

    /// `System::constraint_apply`: `out = A(q) w` (left unchanged on a wrong length or a
    /// singular evaluation, as the trait documents).
    fn constraint_apply(&self) -> TokenStream {
        let nl = self.dim();
        let scalar = self
            .model
            .block(BlockKind::Constraints)
            .is_some_and(|b| b.outputs.iter().all(|o| o.scalar));
        let call = if self.fallible(BlockKind::Constraints) {
            quote!(let Ok(a) = Self::constraints(self, q) else { return };)
        } else {
            quote!(let a = Self::constraints(self, q);)
        };
        let apply = if scalar {
            quote!(out[0] = a * w[0];)
        } else {
            quote!(out.copy_from_slice((a * SVector::from(*w)).as_slice());)
        };
        quote! {
            fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
                let (Ok(q), Ok(w)) = (fixed(q), fixed::<#nl>(w)) else {
                    return;
                };
                #call
                #apply
            }
        }
    }

    /// Phase 4: the `SampledSystem` impl (the plant alone and the sampled controller, for the
    /// runtime's sampled-data loop).
    pub fn sampled_impl(&self) -> TokenStream {
        let ty = self.ty();
        let input_names = self.model.system().inputs.iter().map(|i| i.name.as_str());
        let step_try = self.try_(BlockKind::ControllerStep);
        let plant_try = self.try_(BlockKind::Plant);
        let (u_pat, u_copy, u_arg, u_param) = if self.model.syms().actuators.is_empty() {
            // No inputs: the slice is empty and unused.
            (quote!(), quote!(), quote!(), quote!(_u))
        } else {
            (
                quote!(u_,),
                quote!(u.copy_from_slice(u_.as_slice());),
                quote!(, fixed(u)?),
                quote!(u),
            )
        };
        let step_check = if self.fallible(BlockKind::ControllerStep) {
            quote!()
        } else {
            quote!(finite("controller_step", &[gamma_.as_slice(), z_next_.as_slice()])?;)
        };
        let plant_check = if self.fallible(BlockKind::Plant) {
            quote!()
        } else {
            quote!(finite("plant", &[v_dot_.as_slice()])?;)
        };
        // A tracking controller's step reads the reference's clock; a regulating one ignores it.
        let (t_param, t_) = if self.model.tracking().is_some() {
            (quote!(t), quote!(, t))
        } else {
            (quote!(_t), quote!())
        };
        quote! {
            impl SampledSystem for #ty {
                fn input_names(&self) -> Vec<String> {
                    vec![#(#input_names.to_string()),*]
                }

                fn controller_step(&self, #t_param: f64, q: &[f64], v: &[f64], z: &[f64], h: f64, gamma: &mut [f64], #u_param: &mut [f64], z_next: &mut [f64]) -> Result<(), SystemError> {
                    let (gamma_, #u_pat z_next_) = Self::controller_step(self, fixed(q)?, fixed(v)?, fixed(z)?, h #t_) #step_try;
                    #step_check
                    gamma.copy_from_slice(gamma_.as_slice());
                    #u_copy
                    z_next.copy_from_slice(z_next_.as_slice());
                    Ok(())
                }

                fn plant(&self, q: &[f64], v: &[f64], gamma: &[f64], u: &[f64], v_dot: &mut [f64]) -> Result<(), SystemError> {
                    let _ = u;
                    let v_dot_ = Self::plant(self, fixed(q)?, fixed(v)?, fixed(gamma)? #u_arg) #plant_try;
                    #plant_check
                    v_dot.copy_from_slice(v_dot_.as_slice());
                    Ok(())
                }
            }
        }
    }

    /// Whether an emitted method's text contains `pattern`.
    fn methods_contain(&self, pattern: &str) -> bool {
        self.blocks.iter().any(|(_, c)| c.text.contains(pattern))
    }

    /// Whether a plan step of an emitted block satisfies `f`.
    fn any_step(&self, f: impl Fn(&Step) -> bool) -> bool {
        self.blocks
            .iter()
            .filter_map(|(k, _)| self.model.block(*k))
            .any(|b| b.plan.steps.iter().any(&f))
    }

    /// Whether an emitted method builds a matrix with `rows`: a factorised or bound matrix, or a
    /// matrix-shaped output (see `block::body`).
    fn uses_rows(&self) -> bool {
        self.any_step(|s| matches!(s, Step::Factor { .. } | Step::Matrix { .. }))
            || self
                .blocks
                .iter()
                .filter_map(|(k, _)| self.model.block(*k))
                .any(|b| b.outputs.iter().any(|o| !o.scalar && o.cols != 1))
    }

    /// Phase 5: the module-level items the impls use: the state layout (the helpers are the
    /// runtime's, `nhpid::runtime::generated`).
    pub fn helpers(&self) -> TokenStream {
        let ml = Literal::usize_unsuffixed(self.model.constraint_count());
        let factor_layouts = self.model.system().factors.iter().map(|f| {
            let name = &f.name;
            let kind = ident(f.kind.keyword());
            let vels = f.velocities.iter();
            quote!(FactorLayout {
                name: #name.into(),
                kind: FactorKind::#kind,
                velocities: vec![#(#vels.into()),*],
            })
        });
        quote! {
            /// The factors (in frame order) and the number of constraints.
            fn state_layout() -> Layout {
                Layout::new(vec![#(#factor_layouts),*], #ml)
            }
        }
    }

    /// Phase 6: the module around `body`, with the imports it uses, and the re-export of the
    /// struct.
    pub fn module(&self, body: TokenStream) -> TokenStream {
        // The methods are printed apart from the skeleton: look in both for what they use.
        let skeleton = body.to_string();
        let smatrix = if self.methods_contain("SMatrix") || skeleton.contains("SMatrix") {
            quote!(SMatrix,)
        } else {
            quote!()
        };
        let mut helpers = vec![quote!(finite), quote!(fixed)];
        let factorises = self.any_step(|s| matches!(s, Step::Factor { .. }));
        if factorises {
            helpers.push(quote!(lu));
        }
        helpers.push(quote!(observation));
        helpers.push(quote!(params));
        if self.uses_rows() {
            helpers.push(quote!(rows));
        }
        helpers.push(quote!(set_param));
        if factorises {
            helpers.push(quote!(solve));
        }
        if self.methods_contain("stumpff(") {
            helpers.push(quote!(stumpff));
        }
        if skeleton.contains("copy_checked") {
            helpers.insert(0, quote!(copy_checked));
        }
        let ty = self.ty();
        let module = ident(&self.names.module);
        let mod_doc = format!(
            " The `{}` system of `{}`.",
            self.names.type_name, self.spec_label
        );
        // The spec's numbers are exact values (a decimal π/2 in a reference is the user's
        // number), so clippy's deny-by-default `approx_constant` does not apply to them. The
        // layout is prettyplease's: `rustfmt::skip` keeps a user's `cargo fmt` from relaying
        // out a module that `nhpid generate --check` compares byte for byte.
        quote! {
            #[doc = #mod_doc]
            #[allow(clippy::approx_constant)]
            #[rustfmt::skip]
            pub mod #module {
                use ::nhpid::runtime::generated::{#(#helpers),*};
                use ::nhpid::runtime::nalgebra::{#smatrix SVector};
                use ::nhpid::runtime::{FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, SampledSystem, System, SystemError};
                use std::sync::LazyLock;

                #body
            }

            #[rustfmt::skip]
            pub use #module::#ty;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::tests::model;

    fn emitter(m: &Model) -> SystemEmitter<'_> {
        SystemEmitter::collect(m, "s.nhpid", Threads::One).unwrap()
    }

    #[test]
    fn the_stumpff_helper_is_imported_only_where_a_method_calls_it() {
        let m = model("unicycle");
        let mut e = emitter(&m);
        let without = e.module(quote!()).to_string();
        assert!(!without.contains("stumpff"), "{without}");
        e.blocks[0].1.text.push_str("let c1 = stumpff(1, s);");
        let with = e.module(quote!()).to_string();
        assert!(
            with.contains("set_param , solve , stumpff }")
                || with.contains("set_param , stumpff }"),
            "{with}"
        );
    }

    #[test]
    fn collects_every_block_but_the_christoffel_symbols() {
        let m = model("unicycle");
        let e = emitter(&m);
        let kinds: Vec<BlockKind> = e.blocks.iter().map(|(k, _)| *k).collect();
        assert!(!kinds.contains(&BlockKind::Christoffel));
        assert_eq!(kinds.len(), m.blocks().len() - 1);
        // In file order.
        let mut sorted = kinds.clone();
        sorted.sort();
        assert_eq!(kinds, sorted);
    }

    #[test]
    fn the_struct_has_a_field_per_parameter_and_placeholders_per_block() {
        let m = model("unicycle");
        let e = emitter(&m);
        let s = e.struct_items().to_string();
        assert!(s.contains("pub m : f64"), "{s}");
        assert!(s.contains("pub j : f64"), "{s}");
        assert!(s.contains("pub fn with_j (self , j : f64)"), "{s}");
        let placeholders = s.matches("__nhpid_block !").count();
        assert_eq!(placeholders, e.blocks.len());
    }

    #[test]
    fn a_fallible_rhs_propagates_instead_of_checking_again() {
        let m = model("unicycle");
        let s = emitter(&m).system_impl().to_string();
        assert!(s.contains("copy_checked (v_dot_ . as_slice ()"), "{s}");
        let m = model("ntrailer/ntrailer_1");
        let s = emitter(&m).system_impl().to_string();
        assert!(s.contains("Self :: rhs (self , fixed (q) ? , fixed (v) ? , fixed (z) ?) ?"));
        assert!(!s.contains("copy_checked"), "{s}");
    }

    #[test]
    fn imports_only_the_helpers_in_use() {
        let imports = |spec: &str| {
            let m = model(spec);
            let e = emitter(&m);
            let t = e.module(quote!()).to_string();
            let start = t.find("generated :: {").unwrap();
            t[start..start + t[start..].find('}').unwrap()].to_string()
        };
        let u = imports("unicycle");
        assert!(!u.contains("lu") && !u.contains("solve"), "{u}");
        let n = imports("ntrailer/ntrailer_1");
        assert!(n.contains("lu ,") && n.contains("solve"), "{n}");
    }

    #[test]
    fn inputs_are_copied_only_when_the_spec_has_some() {
        let s = emitter(&model("unicycle")).sampled_impl().to_string();
        assert!(s.contains("_u : & mut [f64]"), "{s}");
        let s = emitter(&model("diffdrive")).sampled_impl().to_string();
        assert!(s.contains("u . copy_from_slice (u_ . as_slice ())"), "{s}");
    }
}
