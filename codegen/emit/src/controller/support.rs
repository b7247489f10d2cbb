//! The module-level functions the controller's methods call (`rows`, `finite`, the LU
//! factorisation and solve, the Stumpff function, the saturation rule) and the pivot tolerance:
//! the controller depends on `nalgebra` only, so it carries them.

use super::module::ControllerModule;
use nhpid_model::BlockKind;
use proc_macro2::TokenStream;
use quote::quote;

impl ControllerModule<'_> {
    /// Every module-level function the methods call, in file order.
    pub fn support_functions(&self) -> TokenStream {
        let real = &self.real;
        let lu_helpers = self.lu_functions();
        // Only where a block calls it, so controllers without rotating references stay as they were.
        let stumpff_helper = if self.blocks.iter().any(|(_, c)| c.text.contains("stumpff(")) {
            crate::helpers::tokens(crate::helpers::STUMPFF, real)
        } else {
            quote!()
        };
        let saturation_helpers = crate::helpers::tokens(crate::helpers::SATURATION, real);
        // Each only where something calls it, so no item of the module is dead code.
        let rows = if self.uses_rows() {
            quote! {
                /// A matrix from its rows (reads like the matrix it builds).
                fn rows<const R: usize, const C: usize>(rows: [[#real; C]; R]) -> SMatrix<#real, R, C> {
                    SMatrix::from_fn(|i, j| rows[i][j])
                }
            }
        } else {
            quote!()
        };
        let finite = if self.uses_finite() {
            quote! {
                /// `ControlError::NonFinite` unless every value is finite.
                fn finite(what: &'static str, parts: &[&[#real]]) -> Result<(), ControlError> {
                    if parts.iter().all(|p| p.iter().all(|x| x.is_finite())) {
                        Ok(())
                    } else {
                        Err(ControlError::NonFinite { what })
                    }
                }
            }
        } else {
            quote!()
        };
        quote! {
            #rows

            #finite

            #lu_helpers

            #stumpff_helper

            #saturation_helpers
        }
    }

    /// Whether a block method builds a matrix with `rows`.
    pub fn uses_rows(&self) -> bool {
        self.blocks.iter().any(|(_, c)| c.text.contains("rows("))
    }

    /// Whether a block method, or `update` (for a step that cannot fail), checks with `finite`.
    fn uses_finite(&self) -> bool {
        !self.fallible(BlockKind::ControllerStep)
            || self.blocks.iter().any(|(_, c)| c.text.contains("finite("))
    }

    /// `Lu`, `lu` and `solve`, when a block factorises.
    fn lu_functions(&self) -> TokenStream {
        if !self.factorises() {
            return quote!();
        }
        let real = &self.real;
        quote! {
            /// An LU factorisation of a `K × K` matrix.
            type Lu<const K: usize> = LU<#real, Const<K>, Const<K>>;

            /// LU with partial pivoting; a pivot below `PIVOT_TOLERANCE` of the largest entry
            /// means singular.
            fn lu<const K: usize>(m: SMatrix<#real, K, K>, what: &'static str) -> Result<Lu<K>, ControlError>
            where
                Const<K>: DimMin<Const<K>, Output = Const<K>>,
            {
                let scale = m.amax().max(#real::MIN_POSITIVE);
                let lu = m.lu();
                if lu.u().diagonal().iter().all(|p| p.abs() > PIVOT_TOLERANCE * scale) {
                    Ok(lu)
                } else {
                    Err(ControlError::Singular { what })
                }
            }

            /// `M⁻¹ b` with a factorisation from [`lu`].
            fn solve<const K: usize>(lu: &Lu<K>, b: [#real; K], what: &'static str) -> Result<SVector<#real, K>, ControlError>
            where
                Const<K>: DimMin<Const<K>, Output = Const<K>>,
            {
                let mut x = SVector::<#real, K>::from(b);
                if lu.solve_mut(&mut x) {
                    Ok(x)
                } else {
                    Err(ControlError::Singular { what })
                }
            }
        }
    }

    /// The relative pivot size below which a factorised matrix counts as singular, when a block
    /// factorises: the simulator's threshold in double precision (about 450 ulp), the same
    /// margin in single.
    pub fn pivot_tolerance(&self) -> TokenStream {
        if !self.factorises() {
            return quote!();
        }
        let real = &self.real;
        let tol = if self.target.single_precision() {
            quote!(5e-5)
        } else {
            quote!(1e-13)
        };
        quote! {
            /// Relative pivot size below which a factorised matrix counts as singular.
            const PIVOT_TOLERANCE: #real = #tol;
        }
    }
}
