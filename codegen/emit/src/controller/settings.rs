//! The controller's settings: the bound on `|z|_G` (and the clamp that applies it), the
//! actuator limits, the integral state, and the parameters and gains by their spec names.

use super::module::ControllerModule;
use crate::block::doc_lines;
use nhpid_model::BlockKind;
use proc_macro2::TokenStream;
use quote::quote;

impl ControllerModule<'_> {
    /// Every setting's methods, in file order.
    pub fn settings(&self) -> TokenStream {
        let limits = self.limit_methods();
        let state = self.state_methods();
        let params = self.param_methods();
        let clamp = self.clamp_method();
        quote! {
            #limits

            #state

            #params

            #clamp
        }
    }

    /// `with_z_limit`, `with_limits`, `set_limits` and `limits`.
    fn limit_methods(&self) -> TokenStream {
        let (real, ty, kcl) = (&self.real, &self.ty, &self.commands);
        let with_limits_doc = doc_lines(&[
            format!(
                "With actuator limits `|c_i| ≤ limits[i]` on {} (in the order of `LIMITS`, and",
                if self.inputs > 0 {
                    "the actuator commands `u`"
                } else {
                    "the force components `γ` (the spec has no `input` items)"
                }
            ),
            format!("`{real}::INFINITY`: none), replacing the spec's."),
        ]);
        quote! {
            /// With `|z|_G` held at most `limit` (positive; infinite: no bound).
            ///
            /// # Errors
            ///
            /// `InvalidParam` for a limit that is not positive (zero, negative, NaN).
            pub fn with_z_limit(self, limit: #real) -> Result<Self, ControlError> {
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
            pub fn with_limits(mut self, limits: [#real; #kcl]) -> Result<Self, ControlError> {
                self.set_limits(limits)?;
                Ok(self)
            }

            /// Sets the actuator limits (see [`with_limits`](Self::with_limits)).
            ///
            /// # Errors
            ///
            /// `InvalidParam` for a limit that is not positive; the limits are then unchanged.
            pub fn set_limits(&mut self, limits: [#real; #kcl]) -> Result<(), ControlError> {
                if !limits.iter().all(|l| *l > 0.0) {
                    return Err(ControlError::InvalidParam { name: "limits" });
                }
                self.limits = limits;
                Ok(())
            }

            /// The actuator limits in force.
            pub fn limits(&self) -> &[#real; #kcl] {
                &self.limits
            }
        }
    }

    /// `reset`, `z` and `set_z`.
    fn state_methods(&self) -> TokenStream {
        let (real, nl) = (&self.real, &self.n);
        quote! {
            /// Forgets the integral state (`z = 0`).
            pub fn reset(&mut self) {
                self.z = [0.0; #nl];
            }

            /// The integral state `z`.
            pub fn z(&self) -> &[#real; #nl] {
                &self.z
            }

            /// Sets the integral state (for example after a restart).
            ///
            /// # Errors
            ///
            /// `InvalidInput` when an entry is not finite.
            pub fn set_z(&mut self, z: [#real; #nl]) -> Result<(), ControlError> {
                if !z.iter().all(|x| x.is_finite()) {
                    return Err(ControlError::InvalidInput { what: "z" });
                }
                self.z = z;
                Ok(())
            }
        }
    }

    /// `param` and `set_param`: a gain obeys the spec's rules (`nhpid_spec::rules`, one
    /// definition, as `nhpid simulate --set` does).
    fn param_methods(&self) -> TokenStream {
        let real = &self.real;
        // With limits that follow parameters, the value is written into a copy, checked with
        // the limits it moves, and the copy kept only if they obey the rule.
        let follow = self.follow_limits();
        let receiver = if follow.is_empty() { "self" } else { "next" };
        let (all_names, all_fields) = self.names.settable_in(receiver);
        let set_arms = all_names.iter().zip(&all_fields).map(|(n, f)| {
            match nhpid_spec::rules::gain_bound(n) {
                Some(nhpid_spec::rules::GainBound::Positive) => quote! {
                    #n if value > 0.0 => &mut #f,
                    #n => return Err(ControlError::InvalidParam { name: #n }),
                },
                Some(nhpid_spec::rules::GainBound::NonNegative) => quote! {
                    #n if value >= 0.0 => &mut #f,
                    #n => return Err(ControlError::InvalidParam { name: #n }),
                },
                None => quote!(#n => &mut #f,),
            }
        });
        let (every_name, every_value) = self.names.all_params();
        let set_body = if follow.is_empty() {
            quote! {
                let slot = match name {
                    #(#set_arms)*
                    _ => return Err(ControlError::UnknownParam),
                };
                *slot = value;
                Ok(())
            }
        } else {
            quote! {
                let mut next = *self;
                let slot = match name {
                    #(#set_arms)*
                    _ => return Err(ControlError::UnknownParam),
                };
                *slot = value;
                #follow
                *self = next;
                Ok(())
            }
        };
        let limits_doc = if follow.is_empty() {
            quote!()
        } else {
            quote! {
                ///
                /// A spec `limit` that reads the parameter is re-evaluated with the new value and
                /// replaces that command's limit in force, as `nhpid simulate --set` does
                /// (`InvalidParam` for a value that makes one negative or not finite, and then
                /// nothing changes).
            }
        };
        let get_arms = every_name
            .iter()
            .zip(&every_value)
            .map(|(n, f)| quote!(#n => #f,));
        quote! {
            /// The value of a parameter or gain by its spec name.
            pub fn param(&self, name: &str) -> Option<#real> {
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
            #limits_doc
            pub fn set_param(&mut self, name: &str, value: #real) -> Result<(), ControlError> {
                if !value.is_finite() {
                    return Err(ControlError::InvalidInput { what: "parameter value" });
                }
                #set_body
            }
        }
    }

    /// `clamp`: `z` scaled back to `z_limit` in the metric norm.
    fn clamp_method(&self) -> TokenStream {
        let (real, nl, cll) = (&self.real, &self.n, &self.config_len);
        let metric_try = self.try_(BlockKind::Metric);
        quote! {
            /// `z` scaled back to `z_limit` in the metric norm at `q` (unchanged without a limit).
            fn clamp(&self, q: &[#real; #cll], z: [#real; #nl]) -> Result<[#real; #nl], ControlError> {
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
        }
    }
}
