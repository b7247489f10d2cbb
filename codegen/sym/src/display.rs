//! Readable infix printing, for diagnostics and docs.

use crate::node::NodeData;
use crate::{Ctx, Func, Id, Rational};

/// Binding strength of the printed form, to decide on parentheses.
const P_SUM: u8 = 1;
const P_PROD: u8 = 2;
const P_POW: u8 = 3;
const P_ATOM: u8 = 4;

impl Ctx {
    /// Readable infix with minimal parentheses: sums in canonical order with `-` for negative
    /// coefficients, products as `2*x*y/z`, powers as `x^2`, `x^(1/3)`, `sqrt(x)`.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let x = cx.symbol("x", SymbolKind::Coordinate);
    /// let y = cx.symbol("y", SymbolKind::Coordinate);
    /// let xy = cx.mul2(x, y);
    /// let e = cx.sub(x, xy);
    /// assert_eq!(cx.display(e), "x - x*y");
    /// let q = cx.div(x, y);
    /// assert_eq!(cx.display(q), "x/y");
    /// ```
    pub fn display(&self, e: Id) -> String {
        let mut s = String::new();
        self.fmt_expr(e, 0, &mut s);
        s
    }

    fn prec(&self, e: Id) -> u8 {
        match self.data(e) {
            NodeData::Num(r) if r.is_negative() || !r.is_integer() => P_SUM,
            NodeData::Num(_) | NodeData::Sym(..) | NodeData::Func(..) => P_ATOM,
            NodeData::Add(_) => P_SUM,
            NodeData::Mul(_) => P_SUM, // may print a leading '-' or a '/'
            NodeData::Pow(_, ex) if ex.is_negative() => P_PROD,
            NodeData::Pow(_, ex) if *ex == Rational::new(1, 2).expect("1/2") => P_ATOM,
            NodeData::Pow(..) => P_POW,
        }
    }

    fn fmt_expr(&self, e: Id, min_prec: u8, out: &mut String) {
        let paren = self.prec(e) <= min_prec && min_prec > 0;
        if paren {
            out.push('(');
        }
        match self.data(e) {
            NodeData::Num(r) => out.push_str(&r.to_string()),
            NodeData::Sym(name, _) => out.push_str(name),
            NodeData::Func(f, a) => {
                out.push_str(f.name());
                out.push('(');
                if let Func::Stumpff(k) = f {
                    out.push_str(&format!("{k}, "));
                }
                self.fmt_expr(*a, 0, out);
                out.push(')');
            }
            NodeData::Pow(..) | NodeData::Mul(_) => self.fmt_product(e, false, out),
            NodeData::Add(terms) => {
                for (i, &t) in terms.iter().enumerate() {
                    let neg = self.is_negative_form(t);
                    match (i, neg) {
                        (0, true) => out.push('-'),
                        (0, false) => {}
                        (_, true) => out.push_str(" - "),
                        (_, false) => out.push_str(" + "),
                    }
                    self.fmt_product(t, neg, out);
                }
            }
        }
        if paren {
            out.push(')');
        }
    }

    /// Prints a term as `coeff*num/den`; with `abs`, prints the magnitude of a negative term
    /// (the caller printed the sign).
    fn fmt_product(&self, e: Id, abs: bool, out: &mut String) {
        let factors: Vec<Id> = match self.data(e) {
            NodeData::Mul(f) => f.to_vec(),
            _ => vec![e],
        };
        let mut coeff = Rational::ONE;
        let mut num: Vec<(Id, Rational)> = Vec::new();
        let mut den: Vec<(Id, Rational)> = Vec::new();
        for f in factors {
            match self.data(f) {
                NodeData::Num(r) => coeff = *r,
                NodeData::Pow(b, ex) if ex.is_negative() => {
                    den.push((*b, ex.checked_neg().unwrap_or(*ex)));
                }
                NodeData::Pow(b, ex) => num.push((*b, *ex)),
                _ => num.push((f, Rational::ONE)),
            }
        }
        if matches!(
            self.data(e),
            NodeData::Add(_) | NodeData::Sym(..) | NodeData::Func(..)
        ) {
            self.fmt_expr(e, 0, out);
            return;
        }
        if coeff.is_negative() {
            if !abs {
                out.push('-');
            }
            coeff = coeff.checked_neg().unwrap_or(coeff);
        }
        let (cn, cd) = (coeff.num(), coeff.den());
        let mut first = true;
        if cn != 1 || num.is_empty() {
            out.push_str(&cn.to_string());
            first = false;
        }
        for (b, ex) in &num {
            if !first {
                out.push('*');
            }
            first = false;
            self.fmt_power(*b, *ex, out);
        }
        let n_den = den.len() + usize::from(cd != 1);
        if n_den > 0 {
            out.push('/');
            if n_den > 1 {
                out.push('(');
            }
            let mut first = true;
            if cd != 1 {
                out.push_str(&cd.to_string());
                first = false;
            }
            for (b, ex) in &den {
                if !first {
                    out.push('*');
                }
                first = false;
                self.fmt_power(*b, *ex, out);
            }
            if n_den > 1 {
                out.push(')');
            }
        }
    }

    fn fmt_power(&self, b: Id, ex: Rational, out: &mut String) {
        if ex.is_one() {
            self.fmt_expr(b, P_PROD, out);
        } else if ex == Rational::new(1, 2).expect("1/2") {
            out.push_str("sqrt(");
            self.fmt_expr(b, 0, out);
            out.push(')');
        } else {
            self.fmt_expr(b, P_POW, out);
            out.push('^');
            if ex.is_integer() && !ex.is_negative() {
                out.push_str(&ex.to_string());
            } else {
                out.push('(');
                out.push_str(&ex.to_string());
                out.push(')');
            }
        }
    }
}
