//! Test-only helpers: a tiny infix parser, numeric environments, the N-trailer.
#![allow(dead_code)]

pub mod trailer;
pub mod tree;

use nhpid_sym::{Ctx, Id, Node, SymbolKind};

/// Kind of a symbol by naming convention: `t a b th*` angles, `m d J k*` parameters,
/// `v* w* dth*` velocities, `q*` rotation entries, everything else a coordinate.
pub fn kind_of(name: &str) -> SymbolKind {
    if matches!(name, "t" | "a" | "b" | "c") || name.starts_with("th") {
        SymbolKind::Angle
    } else if matches!(name, "m" | "d" | "J") || name.starts_with('k') {
        SymbolKind::Parameter
    } else if name.starts_with('v') || name.starts_with('w') || name.starts_with("dth") {
        SymbolKind::Velocity
    } else if name.starts_with('q') {
        SymbolKind::RotationEntry
    } else {
        SymbolKind::Coordinate
    }
}

/// Parses infix `+ - * / ^`, unary minus, parentheses, integers, identifiers and
/// `sin cos tan exp ln sqrt` calls.
pub fn parse(cx: &mut Ctx, s: &str) -> Id {
    let toks: Vec<char> = s.chars().filter(|c| !c.is_whitespace()).collect();
    let mut p = Parser { t: toks, i: 0 };
    let e = p.sum(cx);
    assert_eq!(p.i, p.t.len(), "trailing input in {s:?}");
    e
}

struct Parser {
    t: Vec<char>,
    i: usize,
}

impl Parser {
    fn peek(&self) -> Option<char> {
        self.t.get(self.i).copied()
    }
    fn sum(&mut self, cx: &mut Ctx) -> Id {
        let mut acc = self.product(cx);
        while let Some(c @ ('+' | '-')) = self.peek() {
            self.i += 1;
            let r = self.product(cx);
            acc = if c == '+' {
                cx.add2(acc, r)
            } else {
                cx.sub(acc, r)
            };
        }
        acc
    }
    fn product(&mut self, cx: &mut Ctx) -> Id {
        let mut acc = self.unary(cx);
        while let Some(c @ ('*' | '/')) = self.peek() {
            self.i += 1;
            let r = self.unary(cx);
            acc = if c == '*' {
                cx.mul2(acc, r)
            } else {
                cx.div(acc, r)
            };
        }
        acc
    }
    fn unary(&mut self, cx: &mut Ctx) -> Id {
        if self.peek() == Some('-') {
            self.i += 1;
            let e = self.unary(cx);
            return cx.neg(e);
        }
        self.power(cx)
    }
    fn power(&mut self, cx: &mut Ctx) -> Id {
        let b = self.atom(cx);
        if self.peek() == Some('^') {
            self.i += 1;
            let e = self.unary(cx);
            return cx.pow_expr(b, e).expect("constant exponent");
        }
        b
    }
    fn atom(&mut self, cx: &mut Ctx) -> Id {
        let c = self.peek().expect("unexpected end");
        if c == '(' {
            self.i += 1;
            let e = self.sum(cx);
            assert_eq!(self.peek(), Some(')'));
            self.i += 1;
            return e;
        }
        if c.is_ascii_digit() {
            let mut v: i64 = 0;
            while let Some(d) = self.peek().and_then(|c| c.to_digit(10)) {
                v = v * 10 + i64::from(d);
                self.i += 1;
            }
            return cx.int(v);
        }
        let mut name = String::new();
        while let Some(c) = self.peek().filter(|c| c.is_alphanumeric() || *c == '_') {
            name.push(c);
            self.i += 1;
        }
        assert!(!name.is_empty(), "unexpected {c:?}");
        if self.peek() == Some('(') {
            self.i += 1;
            let a = self.sum(cx);
            assert_eq!(self.peek(), Some(')'));
            self.i += 1;
            return match name.as_str() {
                "sin" => cx.sin(a),
                "cos" => cx.cos(a),
                "tan" => cx.tan(a),
                "exp" => cx.exp(a),
                "ln" => cx.ln(a),
                "sqrt" => cx.sqrt(a),
                f => panic!("unknown function {f}"),
            };
        }
        cx.symbol(&name, kind_of(&name))
    }
}

/// A deterministic pseudo-random value per symbol name (in (0.3, 1.8)), seeded.
pub fn value_of(cx: &Ctx, id: Id, seed: u64) -> f64 {
    let Node::Sym { name, .. } = cx.node(id) else {
        panic!("not a symbol")
    };
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h ^= h >> 33;
    0.3 + 1.5 * ((h % 1_000_003) as f64 / 1_000_003.0)
}
