//! The controller's `update`: one sample of the law, with the input checks, the saturation
//! rule (conditional integration) and the bound on `|z|_G`.

use super::module::ControllerModule;
use crate::block::doc_lines;
use nhpid_model::BlockKind;
use proc_macro2::TokenStream;
use quote::quote;

/// The parts of `update` that depend on whether the spec tracks a reference.
struct Clock {
    /// The parameter `t: real,` (or nothing).
    param: TokenStream,
    /// The argument `, t` passed on to `controller_step` (or nothing).
    arg: TokenStream,
    /// The check that `t` is finite (or nothing).
    check: TokenStream,
    doc: TokenStream,
}

/// The parts of `update` that depend on whether the spec has actuator inputs.
struct Commands {
    /// What `controller_step` returns: `(gamma, u, z_next)` or `(gamma, z_next)`.
    step: TokenStream,
    /// The commands the limits bound: `u`, or `gamma`.
    limited: TokenStream,
    /// The pattern of the step with the advanced `z` (the commands only).
    next: TokenStream,
    /// The pattern of the step that holds `z` (`z_p` only).
    held: TokenStream,
    /// The fields of `Output` besides `saturated`.
    output: TokenStream,
}

impl ControllerModule<'_> {
    fn clock(&self) -> Clock {
        let real = &self.real;
        if self.tracking() {
            Clock {
                param: quote!(t: #real,),
                arg: quote!(, t),
                check: quote! {
                    if !t.is_finite() {
                        return Err(ControlError::InvalidInput { what: "t" });
                    }
                },
                doc: doc_lines(&[
                    "One sample: the control for the measured configuration `q` and frame \
                     velocities"
                        .into(),
                    "`v` at the time `t` of the reference `g_r(t)` (seconds, the spec's clock), \
                     then `z`"
                        .into(),
                    "advanced over the sample period `dt` (seconds).".into(),
                ]),
            }
        } else {
            Clock {
                param: quote!(),
                arg: quote!(),
                check: quote!(),
                doc: doc_lines(&[
                    "One sample: the control for the measured configuration `q` and frame \
                     velocities"
                        .into(),
                    "`v`, then `z` advanced over the sample period `dt` (seconds).".into(),
                ]),
            }
        }
    }

    fn commands(&self) -> Commands {
        if self.inputs > 0 {
            Commands {
                step: quote!((gamma, u, z_next)),
                limited: quote!(u),
                next: quote!((_, c_next, _)),
                held: quote!((_, _, z_p)),
                output: quote!(gamma: gamma.into(), u: commands),
            }
        } else {
            Commands {
                step: quote!((gamma, z_next)),
                limited: quote!(gamma),
                next: quote!((c_next, _)),
                held: quote!((_, z_p)),
                output: quote!(gamma: commands),
            }
        }
    }

    /// The check of the step's outputs: a fallible block checks them itself.
    fn step_check(&self) -> TokenStream {
        if self.fallible(BlockKind::ControllerStep) {
            return quote!();
        }
        let u_part = if self.inputs > 0 {
            quote!(u.as_slice(),)
        } else {
            quote!()
        };
        quote!(finite("controller_step", &[gamma.as_slice(), #u_part z_next.as_slice()])?;)
    }

    /// `update`, with its doc.
    pub fn update_method(&self) -> TokenStream {
        let (real, nl, cll, kcl) = (&self.real, &self.n, &self.config_len, &self.commands);
        let Clock {
            param: t_param,
            arg: t_arg,
            check: t_check,
            doc: update_doc,
        } = self.clock();
        let Commands {
            step: step_pattern,
            limited: commands,
            next: step_next,
            held: step_held,
            output: output_commands,
        } = self.commands();
        let step_check = self.step_check();
        let step_try = self.try_(BlockKind::ControllerStep);
        let layout_doc = doc_lines(&crate::layout::slot_doc_lines(
            &self.model.system().slot_layout(),
        ));
        quote! {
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
            pub fn update(&mut self, q: &[#real; #cll], v: &[#real; #nl], #t_param dt: #real) -> Result<Output, ControlError> {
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
                let mut commands: [#real; #kcl] = #commands.into();
                let mut z_next: [#real; #nl] = z_next.into();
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
        }
    }
}
