//! Helpers the standalone controller carries as source (it depends on `nalgebra` only, so it
//! cannot call `nhpid_runtime::generated`), written once: each is compiled here under test and
//! printed from the same tokens, so what the tests check is what a controller contains.

use proc_macro2::{Group, Ident, TokenStream, TokenTree};

/// Defines the functions twice from one text: `pub(crate) const $source: &str` (their source,
/// printed into a controller) and, under test, the functions themselves in `$module`.
macro_rules! helper_source {
    ($source:ident in $module:ident, $($(#[$meta:meta])* fn $name:ident ($($args:tt)*) $(-> $ret:ty)? $body:block)*) => {
        /// The source of the helpers, as a controller prints it.
        pub(crate) const $source: &str = stringify!($($(#[$meta])* fn $name ($($args)*) $(-> $ret)? $body)*);

        #[cfg(test)]
        pub(crate) mod $module {
            $(pub(crate) fn $name ($($args)*) $(-> $ret)? $body)*
        }
    };
}

/// A helper's source as a controller in `real` prints it: the helpers are written (and tested)
/// in `f64`, and every `f64` type of theirs becomes `real` (`f64::EPSILON` → `f32::EPSILON`).
/// They hold no typed literal.
pub(crate) fn tokens(source: &str, real: &Ident) -> TokenStream {
    let tokens: TokenStream = source.parse().expect("the helpers' source is valid tokens");
    retyped(tokens, real)
}

fn retyped(tokens: TokenStream, real: &Ident) -> TokenStream {
    tokens
        .into_iter()
        .map(|t| match t {
            TokenTree::Ident(i) if i == "f64" => TokenTree::Ident(real.clone()),
            TokenTree::Group(g) => {
                let mut inner = Group::new(g.delimiter(), retyped(g.stream(), real));
                inner.set_span(g.span());
                TokenTree::Group(inner)
            }
            other => other,
        })
        .collect()
}

// The operations are `nhpid_sym::stumpff`'s, in order (a test checks the two agree bit for bit).
// In the controller `sqrt`, `sin`, `sinh`, … resolve to `nalgebra::ComplexField` (libm).
helper_source! {
    STUMPFF in compiled,
    /// The Stumpff function `c_k(s) = Σ_j (−s)^j/(2j + k)!`: `c_1(w·w) = sin|w|/|w|`,
    /// `c_2(w·w) = (1 − cos|w|)/|w|²` and their derivatives, without `0/0` at `w = 0`.
    fn stumpff(k: u32, s: f64) -> f64 {
        if s.is_nan() {
            return s;
        }
        let kf = (k + 1) as f64;
        let (lo, hi) = if k <= 2 {
            (-1.0, 1.0)
        } else {
            (-2.0 * kf * kf, 1.5 * kf * kf)
        };
        if s >= lo && s <= hi {
            let mut inv_fact = 1.0;
            for i in 2..=k {
                inv_fact /= i as f64;
            }
            let mut term = inv_fact;
            let mut sum = term;
            // At most 42 terms (at s = −2·33², k = 32); the bound only guards the loop.
            for j in 1..=200 {
                let a = (2 * j + k - 1) as f64 * (2 * j + k) as f64;
                term = term * -s / a;
                sum += term;
                if term.abs() <= 0.125 * f64::EPSILON * sum.abs() {
                    break;
                }
            }
            return sum;
        }
        let (mut c, mut order) = if k == 0 {
            return if s > 0.0 {
                s.sqrt().cos()
            } else {
                (-s).sqrt().cosh()
            };
        } else if k % 2 == 1 {
            let v = if s > 0.0 {
                let x = s.sqrt();
                x.sin() / x
            } else {
                let y = (-s).sqrt();
                y.sinh() / y
            };
            (v, 1)
        } else {
            let h = if s > 0.0 {
                let x = 0.5 * s.sqrt();
                x.sin() / x
            } else {
                let y = 0.5 * (-s).sqrt();
                y.sinh() / y
            };
            (0.5 * h * h, 2)
        };
        let mut inv_fact = if order == 1 { 1.0 } else { 0.5 };
        for _ in 0..(k - order) / 2 {
            c = (inv_fact - c) / s;
            inv_fact /= ((order + 1) * (order + 2)) as f64;
            order += 2;
        }
        c
    }
}

// The rule of `nhpid_runtime::saturation`, operation for operation (a test checks the two agree
// bit for bit): which commands saturate, whether the integral step winds them up, the clip.
helper_source! {
    SATURATION in saturation,
    /// Marks the commands over their limits (`|c_i| > L_i`; an infinite limit never
    /// saturates) and returns whether any is.
    fn saturated(c: &[f64], limits: &[f64], out: &mut [bool]) -> bool {
        let mut any = false;
        for i in 0..c.len() {
            out[i] = c[i].abs() > limits[i];
            any |= out[i];
        }
        any
    }
    /// Whether the integral step drives a saturated command further out:
    /// `c_i·(c'_i − c_i) > 0` for a saturated `i`, `c'` the commands with the advanced `z`.
    fn winds_up(c: &[f64], c_next: &[f64], saturated: &[bool]) -> bool {
        let mut winds = false;
        for i in 0..c.len() {
            winds |= saturated[i] && c[i] * (c_next[i] - c[i]) > 0.0;
        }
        winds
    }
    /// Clips each command to `±L_i`.
    fn clip(c: &mut [f64], limits: &[f64]) {
        for i in 0..c.len() {
            c[i] = c[i].clamp(-limits[i], limits[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_saturation_and_the_runtime_agree_bit_for_bit() {
        use nhpid_runtime::saturation as rt;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0
        };
        for _ in 0..2000 {
            let c: Vec<f64> = (0..3).map(|_| next()).collect();
            let c_next: Vec<f64> = c.iter().map(|x| x + 0.5 * next()).collect();
            let limits: Vec<f64> = (0..3)
                .map(|_| {
                    let l = next().abs();
                    if l > 3.5 { f64::INFINITY } else { l }
                })
                .collect();
            let (mut a, mut b) = ([false; 3], [false; 3]);
            assert_eq!(
                saturation::saturated(&c, &limits, &mut a),
                rt::saturated(&c, &limits, &mut b)
            );
            assert_eq!(a, b);
            assert_eq!(
                saturation::winds_up(&c, &c_next, &a),
                rt::winds_up(&c, &c_next, &b)
            );
            let (mut x, mut y) = (c.clone(), c.clone());
            saturation::clip(&mut x, &limits);
            rt::clip(&mut y, &limits);
            assert_eq!(
                x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
        }
    }

    /// Arguments on both sides of 0 and of every switch between series and closed form.
    fn arguments() -> Vec<f64> {
        let mut v = vec![0.0, -0.0, 1e-300, 1e-12, 1e-6];
        for i in 1..=400 {
            let x = f64::from(i) * 0.173;
            v.push(x * x * 0.37);
        }
        for k in 0..=34u32 {
            let kf = f64::from(k + 1);
            for edge in [1.0, 1.5 * kf * kf, 2.0 * kf * kf] {
                v.extend([
                    edge,
                    edge * (1.0 + f64::EPSILON),
                    edge * (1.0 - f64::EPSILON),
                ]);
            }
        }
        let neg: Vec<f64> = v.iter().map(|x| -x).collect();
        v.extend(neg);
        v.push(f64::NAN);
        v
    }

    #[test]
    fn the_controller_copy_the_runtime_and_the_symbolic_core_agree_bit_for_bit() {
        for k in 0..=u32::from(nhpid_sym::STUMPFF_MAX_ORDER) {
            for s in arguments() {
                let core = nhpid_sym::stumpff(k, s);
                let runtime = nhpid_runtime::generated::stumpff(k, s);
                let controller = compiled::stumpff(k, s);
                assert_eq!(core.to_bits(), runtime.to_bits(), "runtime c_{k}({s})");
                assert_eq!(
                    core.to_bits(),
                    controller.to_bits(),
                    "controller c_{k}({s})"
                );
            }
        }
    }

    #[test]
    fn the_printed_source_is_the_function_and_retypes_to_single_precision() {
        let tokens: proc_macro2::TokenStream = STUMPFF.parse().expect("valid tokens");
        let item: syn::ItemFn = syn::parse2(tokens).expect("one function");
        assert_eq!(item.sig.ident, "stumpff");
        let f32 = crate::expr::ident("f32");
        let single = super::tokens(STUMPFF, &f32).to_string();
        assert!(!single.contains("f64"), "{single}");
        let double = super::tokens(STUMPFF, &crate::expr::ident("f64"));
        assert_eq!(
            double.to_string(),
            STUMPFF.parse::<TokenStream>().unwrap().to_string()
        );
        // Laid out by the printer like the rest of a controller (it prints some statements,
        // `while` loops for one, as raw tokens).
        let tokens: proc_macro2::TokenStream = STUMPFF.parse().unwrap();
        let printed = crate::print::to_source(tokens, &[], "s.nhpid");
        assert!(
            !printed.contains(" ; ") && !printed.contains(" . "),
            "{printed}"
        );
        assert!(printed.lines().all(|l| l.len() <= 100), "{printed}");
        assert!(single.contains("f32 :: EPSILON"), "{single}");
        let saturation = super::tokens(SATURATION, &f32).to_string();
        assert!(
            saturation.contains("c : & [f32]") && !saturation.contains("f64"),
            "{saturation}"
        );
    }
}
