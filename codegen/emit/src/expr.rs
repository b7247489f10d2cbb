//! Printing one scheduled [`Program`] as Rust expressions: which temporaries get a `let`, their
//! names, and arithmetic with the parentheses the evaluation order needs.

use crate::names::Scope;
use crate::target::Target;
use nhpid_sym::{Ctx, Func, Op, Operand, Program, Rational};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{ToTokens, quote};
use std::cell::RefCell;
use syn::Expr;

/// Binding strength of a printed expression.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
pub enum Prec {
    Sum,
    Prod,
    Unary,
    Atom,
}

/// How an input of the program is referred to.
#[derive(Clone, Debug)]
pub enum InputRef {
    /// A local bound at the top of the body (`let theta = q[2];`).
    Local(String),
    /// Entry `index` of a solve result (`vdot[3]`).
    Solved(String, usize),
    /// An auxiliary computed by the program itself: its output `output`.
    Computed(usize),
    /// A computed auxiliary bound by its own `let` (used more than once).
    ComputedLocal(String),
    /// A scalar output of a called block, bound where the call is (so never hoisted above it).
    CalledScalar(String),
}

pub fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// An `f64` literal that parses to exactly `r.to_f64()` (the tape's value).
pub fn float_lit(x: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(x.abs());
    if x.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// [`float_lit`] as the tree syn parses from it.
fn float_expr(x: f64) -> Expr {
    let lit = tree::lit(Literal::f64_unsuffixed(x.abs()));
    if x.is_sign_negative() {
        tree::neg(lit)
    } else {
        lit
    }
}

fn const_expr(r: Rational) -> (Expr, Prec) {
    let x = r.to_f64();
    let p = if x < 0.0 { Prec::Unary } else { Prec::Atom };
    (float_expr(x), p)
}

/// What a value is printed as, for binding it under another name (see [`Printer::name_of`]).
pub enum Named {
    /// A temporary bound under a hashed name and not yet emitted: it can take another name.
    Hashed(usize),
    /// A name (or an entry of one) already: read it as this input reference.
    As(InputRef),
    /// An expression.
    Expression,
}

/// The temporaries of one program and how each is printed.
pub struct Printer<'a> {
    pub prog: &'a Program,
    pub inputs: Vec<InputRef>,
    /// For each temp: its `let` name, when it is bound rather than inlined.
    pub bound: Vec<Option<String>>,
    pub emitted: Vec<bool>,
    /// Inputs divided by more than once, with the name of their hoisted reciprocal
    /// (`let inv_m = 1.0 / m;` then `x * inv_m`: one division instead of several).
    pub recip: Vec<(usize, String)>,
    /// The trees behind the expression placeholders handed out so far (see
    /// [`Printer::take_spliced`]).
    exprs: RefCell<Vec<Expr>>,
    /// The statement runs handed out so far (their `exprs` unused: those are in `exprs`).
    spliced: Spliced,
    /// The scalar type of typed literals (`2f64.sin()`).
    pub target: Target,
}

/// What stands behind a method's placeholders (see [`Printer::take_spliced`]).
#[derive(Default)]
pub struct Spliced {
    pub exprs: Vec<Expr>,
    pub stmts: Vec<Vec<syn::Stmt>>,
}

impl<'a> Printer<'a> {
    /// Decide bindings: a temp is `let`-bound when used more than once, when it is an atom
    /// worth a name (`sin`, `cos`, `sqrt`, ...), or when it is the base of a power (printed as a
    /// product of its name). Names are claimed in schedule order.
    pub fn new(
        ctx: &Ctx,
        prog: &'a Program,
        inputs: Vec<InputRef>,
        scope: &mut Scope,
        target: Target,
    ) -> Printer<'a> {
        let _ = ctx;
        let mut must = must_bind(prog);
        inline_small(prog, &mut must);
        let recip = reciprocals(prog, &inputs, scope);
        let bound = bind_names(prog, &inputs, &must, scope);
        Printer {
            prog,
            inputs,
            emitted: vec![false; bound.len()],
            bound,
            recip,
            exprs: RefCell::new(Vec::new()),
            spliced: Spliced::default(),
            target,
        }
    }

    /// What `o` prints as: a renamable temporary, an existing name, or an expression.
    pub fn name_of(&self, o: &Operand) -> Named {
        match o {
            Operand::Temp(i) => match &self.bound[*i] {
                Some(name) if name.starts_with("t_") && !self.emitted[*i] => Named::Hashed(*i),
                Some(name) => Named::As(InputRef::ComputedLocal(name.clone())),
                None => Named::Expression,
            },
            Operand::Input(k) => match &self.inputs[*k] {
                InputRef::Computed(j) => self.name_of(&self.prog.outputs[*j]),
                other => Named::As(other.clone()),
            },
            Operand::Const(_) => Named::Expression,
        }
    }

    /// The `let` name of `o` when it is a bound temporary.
    pub fn bound_name(&self, o: &Operand) -> Option<&str> {
        match o {
            Operand::Temp(i) => self.bound[*i].as_deref(),
            _ => None,
        }
    }

    /// The hoisted reciprocals, to bind right after the inputs.
    pub fn reciprocal_lets(&self) -> Vec<TokenStream> {
        self.recip
            .iter()
            .map(|(k, name)| {
                let name = ident(name);
                let (x, _) = self.operand(&Operand::Input(*k));
                quote!(let #name = 1.0 / #x;)
            })
            .collect()
    }

    /// `let` statements for every bound temp `roots` need that is not yet emitted, in schedule
    /// order.
    pub fn emit_needed(&mut self, roots: &[Operand], out: &mut Vec<TokenStream>) {
        let mut need = vec![false; self.prog.temps.len()];
        let mut stack: Vec<usize> = Vec::new();
        let push = |o: &Operand, stack: &mut Vec<usize>, inputs: &[InputRef]| match o {
            Operand::Temp(i) => stack.push(*i),
            Operand::Input(k) => {
                if let InputRef::Computed(j) = &inputs[*k]
                    && let Operand::Temp(i) = self.prog.outputs[*j]
                {
                    stack.push(i);
                }
            }
            Operand::Const(_) => {}
        };
        for r in roots {
            push(r, &mut stack, &self.inputs);
        }
        while let Some(i) = stack.pop() {
            if need[i] || self.emitted[i] {
                continue;
            }
            need[i] = true;
            for o in self.prog.temps[i].op.operands() {
                push(&o, &mut stack, &self.inputs);
            }
        }
        let mut lets = Vec::new();
        // `i` indexes `need`, `emitted` and `bound` alike, and names the temporary.
        #[allow(clippy::needless_range_loop)]
        for i in 0..need.len() {
            if need[i] && !self.emitted[i] {
                if let Some(name) = &self.bound[i] {
                    match self.sin_cos_partner(i) {
                        // `sin` and `cos` of one argument: one `sin_cos` call, both names.
                        Some((j, arg, sin_first)) => {
                            let other = self.bound[j].as_deref().expect("partner is bound");
                            let a = self.receiver(&arg);
                            let (s, c) = if sin_first {
                                (name.as_str(), other)
                            } else {
                                (other, name.as_str())
                            };
                            lets.push(tree::let_pair(s, c, tree::call(a, "sin_cos", None)));
                            self.emitted[j] = true;
                        }
                        None => {
                            let (e, _) = self.op(i);
                            lets.push(tree::let_one(name, e));
                        }
                    }
                }
                self.emitted[i] = true;
            }
        }
        if !lets.is_empty() {
            let k = Literal::usize_unsuffixed(self.spliced.stmts.len());
            self.spliced.stmts.push(lets);
            out.push(quote!(__nhpid_stmts!(#k);));
        }
    }

    /// For a bound `sin(a)` (or `cos(a)`), a bound, not yet emitted `cos(a)` (or `sin(a)`) of the
    /// same argument: `(its index, a, whether temp i is the sine)`.
    fn sin_cos_partner(&self, i: usize) -> Option<(usize, Operand, bool)> {
        let Op::Func(f, a) = &self.prog.temps[i].op else {
            return None;
        };
        let want = match f {
            Func::Sin => Func::Cos,
            Func::Cos => Func::Sin,
            _ => return None,
        };
        let j = self.prog.temps.iter().enumerate().position(|(j, t)| {
            j != i
                && !self.emitted[j]
                && self.bound[j].is_some()
                && matches!(&t.op, Op::Func(g, b) if *g == want && b == a)
        })?;
        Some((j, *a, *f == Func::Sin))
    }

    /// An operand as an expression, in tokens: a placeholder for the tree when it is more than
    /// a name (see [`Printer::take_exprs`]).
    pub fn operand(&self, o: &Operand) -> (TokenStream, Prec) {
        let (e, p) = self.operand_expr(o);
        (self.placed(e), p)
    }

    /// An operand as an expression tree (the arrays and matrices of a method are built as one
    /// tree each and [`Printer::place`]d, so the skeleton parsed holds one placeholder for
    /// them, not one per entry).
    pub fn operand_tree(&self, o: &Operand) -> Expr {
        self.operand_expr(o).0
    }

    /// A tree as tokens: a name as itself, anything larger as a placeholder for the tree.
    pub fn place(&self, e: Expr) -> TokenStream {
        self.placed(e)
    }

    /// The trees the placeholders in the tokens handed out stand for (`__nhpid_expr!(k)` for
    /// expression `k`, `__nhpid_stmts!(k);` for run `k` of `let` statements): the layout printer
    /// is given the trees directly, so the bulk of a method (its arithmetic) is never turned
    /// into tokens and parsed back.
    pub fn take_spliced(&mut self) -> Spliced {
        let mut s = std::mem::take(&mut self.spliced);
        s.exprs = std::mem::take(self.exprs.get_mut());
        s
    }

    /// `e` as tokens: a name as itself, anything larger as a placeholder for the tree.
    fn placed(&self, e: Expr) -> TokenStream {
        if let Expr::Path(p) = &e {
            return p.to_token_stream();
        }
        let mut exprs = self.exprs.borrow_mut();
        let k = Literal::usize_unsuffixed(exprs.len());
        exprs.push(e);
        quote!(__nhpid_expr!(#k))
    }

    /// An operand as an expression tree.
    fn operand_expr(&self, o: &Operand) -> (Expr, Prec) {
        match o {
            Operand::Const(r) => const_expr(*r),
            Operand::Input(k) => match &self.inputs[*k] {
                InputRef::Local(s) | InputRef::ComputedLocal(s) | InputRef::CalledScalar(s) => {
                    (tree::name(s), Prec::Atom)
                }
                InputRef::Solved(s, j) => (
                    tree::index(tree::name(s), Literal::usize_unsuffixed(*j)),
                    Prec::Atom,
                ),
                InputRef::Computed(j) => self.operand_expr(&self.prog.outputs[*j]),
            },
            Operand::Temp(i) => match &self.bound[*i] {
                Some(name) => (tree::name(name), Prec::Atom),
                None => self.op(*i),
            },
        }
    }

    /// The solve or product result entry (`name[i]`) an operand reads, if that is all it is.
    pub fn solved_entry(&self, o: &Operand) -> Option<(&str, usize)> {
        match o {
            Operand::Input(k) => match &self.inputs[*k] {
                InputRef::Solved(s, j) => Some((s.as_str(), *j)),
                InputRef::Computed(j) => self.solved_entry(&self.prog.outputs[*j]),
                _ => None,
            },
            _ => None,
        }
    }

    /// The terms of a sum in the order a reader follows: by the names each term reads as printed
    /// (inputs in the order of the method's parameters, `q` before `v` before `z`, then the
    /// parameters and gains; then named temporaries in the order they are bound), so `kp` terms
    /// come before `kd` terms before `ki` terms, and a constant comes first. The program keeps
    /// its content order (common-subexpression elimination keys on it); ties keep it too, so
    /// the order is stable under an edit that leaves a term's names alone.
    fn reading_order(&self, terms: &[Operand]) -> Vec<Operand> {
        let mut keyed: Vec<(Vec<u32>, Operand)> =
            terms.iter().map(|o| (self.names_read(o), *o)).collect();
        keyed.sort_by(|a, b| a.0.cmp(&b.0));
        keyed.into_iter().map(|(_, o)| o).collect()
    }

    /// The ranks of the names `o` reads as printed (an input by its index, a bound temporary
    /// after all inputs by its schedule index), ascending, the first [`READING_KEY`] of them.
    fn names_read(&self, o: &Operand) -> Vec<u32> {
        let mut ranks = Vec::new();
        let mut stack = vec![*o];
        while let Some(o) = stack.pop() {
            match o {
                Operand::Const(_) => {}
                Operand::Input(k) => match &self.inputs[k] {
                    InputRef::Computed(j) => stack.push(self.prog.outputs[*j]),
                    _ => ranks.push(k as u32),
                },
                Operand::Temp(i) if self.bound[i].is_some() => {
                    ranks.push((self.inputs.len() + i) as u32)
                }
                Operand::Temp(i) => stack.extend(self.prog.temps[i].op.operands().iter()),
            }
        }
        ranks.sort_unstable();
        ranks.dedup();
        ranks.truncate(READING_KEY);
        ranks
    }

    /// An operand printed with at least binding strength `min` (parenthesised otherwise).
    fn at(&self, o: &Operand, min: Prec) -> Expr {
        let (e, p) = self.operand_expr(o);
        if p >= min { e } else { tree::paren(e) }
    }

    /// A method receiver: an atom, with constants typed so the call resolves.
    fn receiver(&self, o: &Operand) -> Expr {
        if let Operand::Const(r) = o {
            let lit = tree::lit(self.target.typed_literal(r.to_f64().abs()));
            return if r.is_negative() {
                tree::paren(tree::neg(lit))
            } else {
                lit
            };
        }
        self.at(o, Prec::Atom)
    }

    /// The expression of temp `i` (its operation, operands printed by reference), as the tree
    /// syn would parse from its tokens (binary operators associate to the left).
    fn op(&self, i: usize) -> (Expr, Prec) {
        use tree::{Bin, binary, call};
        match &self.prog.temps[i].op {
            Op::Add(v) => {
                let v = self.reading_order(v);
                let first = self.at(&v[0], Prec::Sum);
                let e = v[1..].iter().fold(first, |acc, o| {
                    binary(acc, Bin::Add, self.at(o, Prec::Prod))
                });
                (e, Prec::Sum)
            }
            Op::Sub(a, b) => {
                let a = self.at(a, Prec::Sum);
                let b = self.at(b, Prec::Prod);
                (binary(a, Bin::Sub, b), Prec::Sum)
            }
            Op::Mul(v) => {
                let first = self.at(&v[0], Prec::Prod);
                let e = v[1..].iter().fold(first, |acc, o| {
                    binary(acc, Bin::Mul, self.at(o, Prec::Unary))
                });
                (e, Prec::Prod)
            }
            Op::Div(a, b) => {
                if let Some((_, inv)) = self.recip.iter().find(|(k, _)| Operand::Input(*k) == *b) {
                    let inv = tree::name(inv);
                    if *a == Operand::Const(nhpid_sym::Rational::ONE) {
                        return (inv, Prec::Atom);
                    }
                    let a = self.at(a, Prec::Prod);
                    return (binary(a, Bin::Mul, inv), Prec::Prod);
                }
                let a = self.at(a, Prec::Prod);
                let b = self.at(b, Prec::Unary);
                (binary(a, Bin::Div, b), Prec::Prod)
            }
            Op::Neg(a) => (tree::neg(self.at(a, Prec::Unary)), Prec::Unary),
            Op::Powi(a, n) => {
                let a = self.receiver(a);
                match n {
                    2 => (binary(a.clone(), Bin::Mul, a), Prec::Prod),
                    3 => {
                        let sq = binary(a.clone(), Bin::Mul, a.clone());
                        (binary(sq, Bin::Mul, a), Prec::Prod)
                    }
                    n => {
                        let n = tree::lit(Literal::i32_unsuffixed(*n));
                        (call(a, "powi", Some(n)), Prec::Atom)
                    }
                }
            }
            Op::Sqrt(a) => (call(self.receiver(a), "sqrt", None), Prec::Atom),
            Op::Pow(a, e) => {
                let a = self.receiver(a);
                (call(a, "powf", Some(float_expr(*e))), Prec::Atom)
            }
            // A free function (`nhpid_runtime::generated::stumpff`, or the controller's copy).
            Op::Func(Func::Stumpff(k), a) => {
                let (a, _) = self.operand_expr(a);
                let k = tree::lit(Literal::u8_unsuffixed(*k));
                (tree::call_fn("stumpff", vec![k, a]), Prec::Atom)
            }
            Op::Func(f, a) => (call(self.receiver(a), f.name(), None), Prec::Atom),
        }
    }
}

/// How many of a term's names order it among the terms of a sum (enough to separate the terms
/// of the sums the models print; more only costs time).
const READING_KEY: usize = 6;

/// The temps that need a `let`: atoms worth a name (`sin`, `sqrt`, `powf`), bases of powers
/// (printed as products of their name) and temps used more than once.
fn must_bind(prog: &Program) -> Vec<bool> {
    let uses = prog.use_counts();
    let mut must = vec![false; prog.temps.len()];
    for (i, t) in prog.temps.iter().enumerate() {
        match &t.op {
            Op::Func(..) | Op::Sqrt(_) | Op::Pow(..) => must[i] = true,
            _ => {}
        }
        if let Op::Powi(Operand::Temp(b), _) = &t.op {
            must[*b] = true;
        }
        if uses[i] >= 2 {
            must[i] = true;
        }
    }
    must
}

/// Small multi-use expressions (a product or difference of two atoms) read better inlined, and
/// cost nothing: the compiler's value numbering shares them again. Clears `must` for them.
fn inline_small(prog: &Program, must: &mut [bool]) {
    let n = prog.temps.len();
    let mut is_base = vec![false; n];
    for t in &prog.temps {
        if let Op::Powi(Operand::Temp(b), _) = &t.op {
            is_base[*b] = true;
        }
    }
    let mut weight = vec![0u32; n];
    for (i, t) in prog.temps.iter().enumerate() {
        let w: u32 = 1 + t
            .op
            .operands()
            .iter()
            .map(|o| match o {
                Operand::Temp(j) if !must[*j] => weight[*j],
                _ => 0,
            })
            .sum::<u32>();
        weight[i] = w;
        let atom = matches!(t.op, Op::Func(..) | Op::Sqrt(_) | Op::Pow(..));
        if must[i] && !atom && !is_base[i] && w <= 2 && t.op.operands().len() <= 2 {
            must[i] = false;
        }
    }
}

/// Inputs divided by more than once, with the name of their hoisted reciprocal (`inv_m`), in
/// input order.
fn reciprocals(prog: &Program, inputs: &[InputRef], scope: &mut Scope) -> Vec<(usize, String)> {
    let mut divisions: Vec<(usize, u32)> = Vec::new();
    for t in &prog.temps {
        if let Op::Div(_, Operand::Input(k)) = &t.op
            && matches!(inputs[*k], InputRef::Local(_))
        {
            match divisions.iter_mut().find(|(j, _)| j == k) {
                Some((_, c)) => *c += 1,
                None => divisions.push((*k, 1)),
            }
        }
    }
    divisions.sort();
    divisions
        .into_iter()
        .filter(|&(_, c)| c >= 2)
        .map(|(k, _)| {
            let InputRef::Local(name) = &inputs[k] else {
                unreachable!("filtered to locals")
            };
            (k, scope.claim(&format!("inv_{name}")))
        })
        .collect()
}

/// The `let` name of every temp `must` binds, claimed in schedule order: by meaning where the
/// operation has one (`s_theta`, `sqrt_m`, `x_sq`), else by content hash (`t_3fa91c`).
fn bind_names(
    prog: &Program,
    inputs: &[InputRef],
    must: &[bool],
    scope: &mut Scope,
) -> Vec<Option<String>> {
    let mut bound: Vec<Option<String>> = vec![None; prog.temps.len()];
    for (i, t) in prog.temps.iter().enumerate() {
        if !must[i] {
            continue;
        }
        bound[i] = Some(match wanted_name(&t.op, inputs, &bound) {
            Ok(name) if !scope.is_taken(&name) => scope.claim(&name),
            Ok(_) => scope.claim_hashed("t", t.key),
            Err(prefix) => scope.claim_hashed(&prefix, t.key),
        });
    }
    bound
}

/// The name an operation's value means (`Ok`), or the prefix of its hashed name (`Err`).
fn wanted_name(op: &Op, inputs: &[InputRef], bound: &[Option<String>]) -> Result<String, String> {
    let meaning = |o: &Operand| -> Option<String> {
        match o {
            Operand::Input(k) => match &inputs[*k] {
                InputRef::Local(s) | InputRef::ComputedLocal(s) | InputRef::CalledScalar(s) => {
                    Some(s.clone())
                }
                InputRef::Solved(s, j) => Some(format!("{s}{j}")),
                InputRef::Computed(_) => None,
            },
            Operand::Temp(j) => bound[*j].clone().filter(|s| !s.starts_with("t_")),
            Operand::Const(_) => None,
        }
    };
    match op {
        Op::Func(f, a) => {
            let p: String = match f {
                Func::Sin => "s".into(),
                Func::Cos => "c".into(),
                Func::Tan => "tan".into(),
                Func::Atan => "atan".into(),
                Func::Exp => "exp".into(),
                Func::Ln => "ln".into(),
                Func::Sqrt => "sqrt".into(),
                // The Stumpff function's usual name: `c2_s` for `c_2(s)`.
                Func::Stumpff(k) => format!("c{k}"),
            };
            meaning(a).map(|m| format!("{p}_{m}")).ok_or(p)
        }
        Op::Sqrt(a) => meaning(a).map(|m| format!("sqrt_{m}")).ok_or("sqrt".into()),
        Op::Powi(a, k) => meaning(a)
            .map(|m| match k {
                2 => format!("{m}_sq"),
                3 => format!("{m}_cu"),
                k => format!("{m}_pow{k}"),
            })
            .ok_or("t".into()),
        _ => Err("t".into()),
    }
}

/// Constructors of the syn trees the printer emits: the nodes syn's parser would build from the
/// same tokens, without the tokens.
pub(crate) mod tree {
    use proc_macro2::Literal;
    use syn::punctuated::Punctuated;
    use syn::{
        BinOp, Expr, ExprBinary, ExprIndex, ExprLit, ExprMethodCall, ExprParen, ExprUnary, Pat,
        Stmt,
    };

    #[derive(Clone, Copy)]
    pub enum Bin {
        Add,
        Sub,
        Mul,
        Div,
    }

    pub fn name(s: &str) -> Expr {
        Expr::Path(syn::ExprPath {
            attrs: Vec::new(),
            qself: None,
            path: super::ident(s).into(),
        })
    }

    pub fn lit(l: Literal) -> Expr {
        Expr::Lit(ExprLit {
            attrs: Vec::new(),
            lit: syn::Lit::new(l),
        })
    }

    pub fn neg(e: Expr) -> Expr {
        Expr::Unary(ExprUnary {
            attrs: Vec::new(),
            op: syn::UnOp::Neg(Default::default()),
            expr: Box::new(e),
        })
    }

    pub fn paren(e: Expr) -> Expr {
        Expr::Paren(ExprParen {
            attrs: Vec::new(),
            paren_token: Default::default(),
            expr: Box::new(e),
        })
    }

    pub fn index(e: Expr, i: Literal) -> Expr {
        Expr::Index(ExprIndex {
            attrs: Vec::new(),
            expr: Box::new(e),
            bracket_token: Default::default(),
            index: Box::new(lit(i)),
        })
    }

    pub fn binary(left: Expr, op: Bin, right: Expr) -> Expr {
        let op = match op {
            Bin::Add => BinOp::Add(Default::default()),
            Bin::Sub => BinOp::Sub(Default::default()),
            Bin::Mul => BinOp::Mul(Default::default()),
            Bin::Div => BinOp::Div(Default::default()),
        };
        Expr::Binary(ExprBinary {
            attrs: Vec::new(),
            left: Box::new(left),
            op,
            right: Box::new(right),
        })
    }

    fn pat(name: &str) -> Pat {
        Pat::Ident(syn::PatIdent {
            attrs: Vec::new(),
            by_ref: None,
            mutability: None,
            ident: super::ident(name),
            subpat: None,
        })
    }

    fn local(pat: Pat, init: Expr) -> Stmt {
        Stmt::Local(syn::Local {
            attrs: Vec::new(),
            let_token: Default::default(),
            modifiers: Default::default(),
            pat,
            init: Some(syn::LocalInit {
                eq_token: Default::default(),
                expr: Box::new(init),
                diverge: None,
            }),
            semi_token: Default::default(),
        })
    }

    /// `let name = init;`
    pub fn let_one(name: &str, init: Expr) -> Stmt {
        local(pat(name), init)
    }

    /// `let (a, b) = init;`
    pub fn let_pair(a: &str, b: &str, init: Expr) -> Stmt {
        let mut elems = Punctuated::new();
        elems.push(pat(a));
        elems.push(pat(b));
        let tuple = Pat::Tuple(syn::PatTuple {
            attrs: Vec::new(),
            paren_token: Default::default(),
            elems,
        });
        local(tuple, init)
    }

    /// `[elems…]`.
    pub fn array(elems: Vec<Expr>) -> Expr {
        Expr::Array(syn::ExprArray {
            attrs: Vec::new(),
            bracket_token: Default::default(),
            elems: elems.into_iter().collect(),
        })
    }

    /// `rows([[…], …])`: a matrix by rows of `cols` entries.
    pub fn rows(entries: Vec<Expr>, cols: usize) -> Expr {
        let mut rows = Vec::with_capacity(entries.len() / cols.max(1));
        let mut it = entries.into_iter().peekable();
        while it.peek().is_some() {
            rows.push(array(it.by_ref().take(cols).collect()));
        }
        call_fn("rows", vec![array(rows)])
    }

    /// `SVector::from([elems…])`.
    pub fn svector(elems: Vec<Expr>) -> Expr {
        let mut path = syn::Path::from(super::ident("SVector"));
        path.segments
            .push(syn::PathSegment::from(super::ident("from")));
        Expr::Call(syn::ExprCall {
            attrs: Vec::new(),
            func: Box::new(Expr::Path(syn::ExprPath {
                attrs: Vec::new(),
                qself: None,
                path,
            })),
            paren_token: Default::default(),
            args: std::iter::once(array(elems)).collect(),
        })
    }

    /// `function(args…)`, a free function by name.
    pub fn call_fn(function: &str, args: Vec<Expr>) -> Expr {
        Expr::Call(syn::ExprCall {
            attrs: Vec::new(),
            func: Box::new(name(function)),
            paren_token: Default::default(),
            args: args.into_iter().collect(),
        })
    }

    /// `receiver.method(arg)` (no argument when `arg` is `None`).
    pub fn call(receiver: Expr, method: &str, arg: Option<Expr>) -> Expr {
        let mut args = Punctuated::new();
        if let Some(a) = arg {
            args.push(a);
        }
        Expr::MethodCall(ExprMethodCall {
            attrs: Vec::new(),
            receiver: Box::new(receiver),
            dot_token: Default::default(),
            method: super::ident(method),
            turbofish: None,
            paren_token: Default::default(),
            args,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arrays and matrices built as trees are the trees syn parses from their tokens (the
    /// printer lays them out the same).
    #[test]
    fn built_arrays_are_the_parsed_ones() {
        let e = |s: &str| syn::parse_str::<Expr>(s).unwrap();
        let text = |x: Expr| x.to_token_stream().to_string();
        let entries = || vec![e("a"), e("-(1.5 * b)"), e("c"), e("0.0")];
        assert_eq!(
            text(tree::rows(entries(), 2)),
            text(e("rows([[a, -(1.5 * b)], [c, 0.0]])"))
        );
        assert_eq!(
            text(tree::svector(entries())),
            text(e("SVector::from([a, -(1.5 * b), c, 0.0])"))
        );
        assert_eq!(
            text(tree::array(entries())),
            text(e("[a, -(1.5 * b), c, 0.0]"))
        );
    }
    use nhpid_sym::SymbolKind;

    /// The `let`s and outputs of `outputs` over the inputs `names`, as one string.
    fn printed(
        cx: &Ctx,
        inputs: &[nhpid_sym::Id],
        names: &[&str],
        outputs: &[nhpid_sym::Id],
    ) -> String {
        let prog = Program::new(cx, inputs, outputs).unwrap();
        let refs = names
            .iter()
            .map(|n| InputRef::Local(n.to_string()))
            .collect();
        let mut scope = Scope::new(crate::block::RESERVED);
        let mut p = Printer::new(cx, &prog, refs, &mut scope, Target::SIMULATION);
        let mut out = Vec::new();
        p.emit_needed(&prog.outputs, &mut out);
        let outs: Vec<TokenStream> = prog.outputs.iter().map(|o| p.operand(o).0).collect();
        // The trees behind the placeholders, then the outputs.
        let spliced = p.take_spliced();
        let mut text: Vec<String> = spliced
            .stmts
            .iter()
            .flatten()
            .map(|s| s.to_token_stream().to_string())
            .collect();
        text.extend(
            spliced
                .exprs
                .iter()
                .map(|e| e.to_token_stream().to_string()),
        );
        text.extend(outs.iter().map(|t| t.to_string()));
        text.join("\n")
    }

    #[test]
    fn a_stumpff_function_prints_as_a_call_of_the_helper_with_its_order() {
        let mut cx = Ctx::new();
        let s = cx.symbol("s", SymbolKind::Auxiliary);
        let x = cx.symbol("x", SymbolKind::Coordinate);
        let c2 = cx.stumpff(2, s);
        let e = cx.mul2(x, c2);
        let text = printed(&cx, &[s, x], &["s", "x"], &[e, c2]);
        assert!(text.contains("let c2_s = stumpff (2 , s) ;"), "{text}");
        assert!(text.contains("x * c2_s"), "{text}");
        // Of an expression: the argument printed whole inside the call, the name hashed.
        let x2 = cx.powi(x, 2);
        let arg = cx.add2(s, x2);
        let c1 = cx.stumpff(1, arg);
        let text = printed(&cx, &[s, x], &["s", "x"], &[c1]);
        assert!(text.contains("stumpff (1 , s + x * x)"), "{text}");
        assert!(text.contains("let c1_"), "{text}");
    }
}
