//! The spec's `limit`s that read parameters: `set_param` re-evaluates them, so the saturation
//! bound follows a parameter as it does under `nhpid simulate --set`, with the one rule both
//! apply ([`LIMIT_BOUND`](nhpid_spec::rules::LIMIT_BOUND)).
//!
//! A limit that reads no parameter is the constant `LIMITS` holds; a spec without
//! parameter-dependent limits (every shipped one) gets none of this code.

use super::module::ControllerModule;
use crate::expr::float_lit;
use nhpid_spec::rules::{GainBound, LIMIT_BOUND};
use nhpid_spec::{BinOp, Expr};
use proc_macro2::{Literal, TokenStream};
use quote::{ToTokens, quote};

/// One command whose spec limit reads parameters.
struct Following {
    /// The command's index in `limits`.
    command: usize,
    /// The limit expression, reading the parameter fields.
    value: TokenStream,
    /// The parameters it reads (indices into the spec's parameters).
    reads: Vec<usize>,
}

impl ControllerModule<'_> {
    /// The commands whose limit reads a parameter `set_param` can change (none when the
    /// parameters are compiled in as constants).
    fn following(&self) -> Vec<Following> {
        if self.names.params_fixed() {
            return Vec::new();
        }
        let sys = self.model.system();
        sys.inputs
            .iter()
            .enumerate()
            .filter_map(|(command, input)| {
                let expr = &input.limit.as_ref()?.expr.value;
                let mut reads = Vec::new();
                params_read(expr, &mut reads);
                reads.sort_unstable();
                reads.dedup();
                (!reads.is_empty()).then(|| Following {
                    command,
                    value: self.value_of(expr),
                    reads,
                })
            })
            .collect()
    }

    /// Whether some limit follows a parameter (so `set_param` re-evaluates limits).
    pub fn limits_follow_params(&self) -> bool {
        !self.following().is_empty()
    }

    /// The statement `set_param` runs after writing parameter `name` into `next`: each limit
    /// that reads it, re-evaluated, `InvalidParam` when one breaks the rule. Empty without
    /// parameter-dependent limits.
    pub fn follow_limits(&self) -> TokenStream {
        let following = self.following();
        if following.is_empty() {
            return quote!();
        }
        let real = &self.real;
        let admits = match LIMIT_BOUND {
            GainBound::Positive => quote!(limit > 0.0),
            GainBound::NonNegative => quote!(limit >= 0.0),
        };
        let sys = self.model.system();
        let arms = (0..sys.params.len()).filter_map(|p| {
            let mine: Vec<&Following> = following.iter().filter(|f| f.reads.contains(&p)).collect();
            if mine.is_empty() {
                return None;
            }
            let name = &sys.params[p].name;
            let sets = mine.iter().map(|f| {
                let (k, value) = (Literal::usize_unsuffixed(f.command), &f.value);
                quote!(next.limits[#k] = admitted(#value, #name)?;)
            });
            Some(quote!(if name == #name { #(#sets)* }))
        });
        quote! {
            // The spec's limits that read the parameter follow it (as `nhpid simulate --set`).
            let admitted = |limit: #real, name: &'static str| {
                if limit.is_finite() && #admits {
                    Ok(limit)
                } else {
                    Err(ControlError::InvalidParam { name })
                }
            };
            #(#arms)else*
        }
    }

    /// A parameter-only spec expression as Rust over `next`'s fields, evaluated as the spec's
    /// evaluator does (integer powers by `powi`), parenthesised where precedence needs it.
    ///
    /// Each `let` the expression reads is bound once, in dependency order, and named where it is
    /// used: a chain of `let`s that each use the previous two stays the size the spec wrote, not
    /// the exponentially larger tree it stands for.
    fn value_of(&self, e: &Expr) -> TokenStream {
        let mut lets = Vec::new();
        lets_in_order(e, &mut Vec::new(), &mut lets);
        let value = self.term(e).0;
        if lets.is_empty() {
            return value;
        }
        let real = &self.real;
        let bindings = lets.iter().map(|(k, body)| {
            let name = self.let_ident(*k);
            let body = self.term(body).0;
            // Typed, so that a `let` of numbers alone can receive a float method (`c.sqrt()`).
            quote!(let #name: #real = #body;)
        });
        quote!({ #(#bindings)* #value })
    }

    /// The local that holds `let` `k`'s value: its spec name, prefixed so that no `let` can
    /// shadow the generated code's own names (`next`, `limit`, `name`).
    fn let_ident(&self, k: usize) -> proc_macro2::Ident {
        crate::expr::ident(&format!("let_{}", self.model.system().lets[k].name))
    }

    /// `e` as the receiver of a float method: a number typed with the scalar's suffix
    /// (`2f64.sqrt()`; an untyped `2.0.sqrt()` does not compile), anything else as an atom.
    fn receiver(&self, e: &Expr) -> TokenStream {
        if let Expr::Num(n) = e {
            let x = n.to_f64();
            let lit: Literal = format!("{}{}", x.abs(), self.real)
                .parse()
                .expect("digits and a suffix are a literal");
            return if x.is_sign_negative() {
                quote!((-#lit))
            } else {
                quote!(#lit)
            };
        }
        let (t, p) = self.term(e);
        if p < 4 { quote!((#t)) } else { t }
    }

    /// [`value_of`](Self::value_of) with the precedence of the result: 1 a sum, 2 a product,
    /// 3 a negation, 4 an atom or a method call.
    fn term(&self, e: &Expr) -> (TokenStream, u8) {
        let at_least = |e: &Expr, prec: u8| {
            let (t, p) = self.term(e);
            if p < prec { quote!((#t)) } else { t }
        };
        match e {
            Expr::Num(n) => {
                let x = n.to_f64();
                (float_lit(x), if x.is_sign_negative() { 3 } else { 4 })
            }
            Expr::Param(p) => {
                let f = crate::expr::ident(&self.names.param_fields[*p]);
                (quote!(next.#f), 4)
            }
            Expr::Let(k, _) => (self.let_ident(*k).into_token_stream(), 4),
            Expr::Neg(a) => {
                let a = at_least(a, 3);
                (quote!(-#a), 3)
            }
            Expr::Binary(BinOp::Pow, a, b) => {
                let a = self.receiver(a);
                // The spec's rule (`nhpid_spec`'s `pow`): `powi` when the exponent's value is an
                // integer of magnitude at most 64, `powf` otherwise; decided here when the
                // exponent is a number, by the same test at run time when it is not.
                let integer = |e: &Expr| match e.without_lets() {
                    Expr::Num(n) if n.den == 1 && n.num.abs() <= 64 => Some(n.num as i32),
                    _ => None,
                };
                let exponent = match b.without_lets() {
                    Expr::Neg(k) => integer(k).map(|k| -k),
                    b => integer(b),
                };
                if let Some(k) = exponent {
                    let k = Literal::i32_unsuffixed(k);
                    return (quote!(#a.powi(#k)), 4);
                }
                match b.without_lets() {
                    Expr::Num(n) => {
                        let b = float_lit(n.to_f64());
                        (quote!(#a.powf(#b)), 4)
                    }
                    _ => {
                        let (real, b) = (&self.real, self.term(b).0);
                        let pow = quote! {{
                            let (base, exponent): (#real, #real) = (#a, #b);
                            if exponent.fract() == 0.0 && exponent.abs() <= 64.0 {
                                base.powi(exponent as i32)
                            } else {
                                base.powf(exponent)
                            }
                        }};
                        (pow, 4)
                    }
                }
            }
            Expr::Binary(op, a, b) => {
                // Left-associative, and evaluated as the spec's tree says: an operand of the same
                // precedence on the right keeps its parentheses (`a * (b / c)` is not
                // `a * b / c` in floating point).
                let (prec, op) = match op {
                    BinOp::Add => (1, quote!(+)),
                    BinOp::Sub => (1, quote!(-)),
                    BinOp::Mul => (2, quote!(*)),
                    BinOp::Div => (2, quote!(/)),
                    BinOp::Pow => unreachable!("matched above"),
                };
                let (a, b) = (at_least(a, prec), at_least(b, prec + 1));
                (quote!(#a #op #b), prec)
            }
            Expr::Call(f, a) => {
                let a = self.receiver(a);
                // Each of the language's functions is the float method of its name (`ln`, `atan`).
                let method = crate::expr::ident(nhpid_spec::vocab::func_name(*f));
                (quote!(#a.#method()), 4)
            }
            // The checker admits numbers, parameters and functions of them only in a limit.
            Expr::Coord(_) | Expr::Entry { .. } | Expr::Vel(_) | Expr::Dot(_) | Expr::Time => {
                unreachable!("a limit is a constant expression (checked)")
            }
        }
    }
}

/// The names of the parameters some spec limit reads and `set_param` can change (none when the
/// parameters are compiled in as constants), in spec order: what the C header documents.
pub fn params_limits_read(
    model: &nhpid_model::Model,
    names: &crate::layout::SystemNames,
) -> Vec<String> {
    if names.params_fixed() {
        return Vec::new();
    }
    let sys = model.system();
    let mut reads = Vec::new();
    for limit in sys.inputs.iter().filter_map(|i| i.limit.as_ref()) {
        params_read(&limit.expr.value, &mut reads);
    }
    reads.sort_unstable();
    reads.dedup();
    reads
        .into_iter()
        .map(|p| sys.params[p].name.clone())
        .collect()
}

/// The parameters `e` reads, each `let` body looked into once.
fn params_read(e: &Expr, out: &mut Vec<usize>) {
    let found = std::cell::RefCell::new(Vec::new());
    e.any_node(&|n| {
        if let Expr::Param(p) = n {
            found.borrow_mut().push(*p);
        }
        false
    });
    out.extend(found.into_inner());
}

/// The `let`s `e` reads, directly or through other `let`s, each once and after the `let`s its
/// body reads (post-order over the DAG; `seen` is indexed by the `let`'s index).
fn lets_in_order<'e>(e: &'e Expr, seen: &mut Vec<bool>, out: &mut Vec<(usize, &'e Expr)>) {
    match e {
        Expr::Let(k, body) => {
            if seen.len() <= *k {
                seen.resize(k + 1, false);
            }
            if !std::mem::replace(&mut seen[*k], true) {
                lets_in_order(body, seen, out);
                out.push((*k, body));
            }
        }
        Expr::Neg(a) | Expr::Call(_, a) | Expr::Dot(a) => lets_in_order(a, seen, out),
        Expr::Binary(_, a, b) => {
            lets_in_order(a, seen, out);
            lets_in_order(b, seen, out);
        }
        Expr::Num(_)
        | Expr::Param(_)
        | Expr::Coord(_)
        | Expr::Entry { .. }
        | Expr::Vel(_)
        | Expr::Time => {}
    }
}
