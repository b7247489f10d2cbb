//! rustfmt's `expr.rs` for the expressions the generator emits: the dispatch, literals, paths,
//! unary operators, parentheses, indexing, calls, arrays, tuples, struct literals, closures,
//! macros, `if`, `match` and `return`.

use super::lists::{self, Definitive, Item, ListFormatting, ListTactic, Trailing};
use super::overflow::{self, Arg, Kind};
use super::shape::Shape;
use super::{MAX_WIDTH, STRUCT_LIT_WIDTH, TAB, chains, pairs, stmts, types};
use super::{first_line_width, last_line_width, wrap_str};
use nhpid_sym::HashMap;
use quote::ToTokens;
use std::cell::{Cell, RefCell};
use syn::Expr;

thread_local! {
    /// rustfmt's `inside_macro`: formatting the arguments of a function-like macro.
    static INSIDE_MACRO: Cell<bool> = const { Cell::new(false) };
}

fn inside_macro() -> bool {
    INSIDE_MACRO.with(|c| c.get())
}

/// An expression as a sub-expression.
pub fn expr(e: &Expr, shape: Shape) -> Option<String> {
    format_expr(e, false, shape)
}

/// The key of a memoised rewrite: the node (by address, valid while its tree is printed), the
/// shape and the flags that change a rewrite.
type Key = (usize, bool, usize, usize, usize, usize, bool, bool);

thread_local! {
    /// Rewrites already made while printing the current tree. rustfmt rewrites a sub-expression
    /// once per layout it tries, so nested sums cost a factor per level; every rewrite is a pure
    /// function of the node and the key, so remembering it changes no output.
    static MEMO: RefCell<HashMap<Key, Option<String>>> = RefCell::new(HashMap::default());
    /// Inside a tree built while printing (a macro's parsed arguments): its nodes live only
    /// for the call, so their addresses are no key.
    static NO_MEMO: Cell<usize> = const { Cell::new(0) };
}

/// `f` on a temporary tree: nothing in it is memoised.
pub fn without_memo<R>(f: impl FnOnce() -> R) -> R {
    NO_MEMO.with(|c| c.set(c.get() + 1));
    let r = f();
    NO_MEMO.with(|c| c.set(c.get() - 1));
    r
}

/// Forgets the memoised rewrites (at the start and end of printing a tree, whose node addresses
/// the keys hold).
pub fn clear_memo() {
    MEMO.with(|m| m.borrow_mut().clear());
    FLAT.with(|m| m.borrow_mut().clear());
    LOWER.with(|m| m.borrow_mut().clear());
}

thread_local! {
    /// The one-line width of "plain" expressions (see [`plain_width`]), by node address.
    static FLAT: RefCell<HashMap<usize, Option<usize>>> = RefCell::new(HashMap::default());
}

/// The one-line width of a plain expression — literals, paths, and operators, parentheses,
/// indexing, field access, casts, references and argument-less method calls over plain
/// expressions — or `None` for any other. For these, every rustfmt rewrite in a shape at least
/// as wide as the text is exactly the text (no width heuristic applies below `chain_width`), so
/// the printer writes it without trying layouts: most sub-expressions of a long sum fit.
fn plain_width(e: &Expr) -> Option<usize> {
    let key = e as *const Expr as usize;
    if let Some(hit) = FLAT.with(|m| m.borrow().get(&key).copied()) {
        return hit;
    }
    let w = plain_width_uncached(e);
    FLAT.with(|m| m.borrow_mut().insert(key, w));
    w
}

fn innermost(mut e: &Expr) -> &Expr {
    while let Expr::Paren(q) = e {
        e = &q.expr;
    }
    e
}

/// The width of `x`'s `Display` text when it is ASCII, counted without building the text.
fn ascii_width(x: &dyn std::fmt::Display) -> Option<usize> {
    struct Count(usize, bool);
    impl std::fmt::Write for Count {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            self.0 += s.len();
            self.1 &= s.is_ascii();
            Ok(())
        }
    }
    let mut c = Count(0, true);
    std::fmt::write(&mut c, format_args!("{x}")).ok()?;
    c.1.then_some(c.0)
}

fn plain_width_uncached(e: &Expr) -> Option<usize> {
    Some(match e {
        Expr::Lit(l) => match &l.lit {
            syn::Lit::Str(_) => return None,
            syn::Lit::Int(i) => ascii_width(&i.token())?,
            syn::Lit::Float(f) => ascii_width(&f.token())?,
            other => lit_text(other).len(),
        },
        Expr::Path(p) if p.qself.is_none() && types::simple_ident(&p.path).is_some() => {
            ascii_width(types::simple_ident(&p.path)?)?
        }
        Expr::Path(p) => {
            let s = types::expr_path(p);
            if !s.is_ascii() {
                return None;
            }
            s.len()
        }
        Expr::Paren(p) => plain_width(innermost(&p.expr))? + 2,
        Expr::Unary(u) => plain_width(&u.expr)? + 1,
        Expr::Reference(r) if r.mutability.is_none() => plain_width(&r.expr)? + 1,
        Expr::Binary(b) => {
            plain_width(&b.left)? + pairs::op_str(&b.op).len() + 2 + plain_width(&b.right)?
        }
        Expr::Index(i) => plain_width(&i.expr)? + plain_width(&i.index)? + 2,
        Expr::Field(f) => match &f.member {
            syn::Member::Named(n) => plain_width(&f.base)? + 1 + n.to_string().len(),
            syn::Member::Unnamed(_) => return None,
        },
        Expr::Cast(c) if matches!(&*c.ty, syn::Type::Path(_)) => {
            plain_width(&c.expr)? + 4 + types::ty_flat(&c.ty).len()
        }
        Expr::MethodCall(m) if m.args.is_empty() && m.turbofish.is_none() => {
            let w = plain_width(&m.receiver)? + m.method.to_string().len() + 3;
            if w > super::CHAIN_WIDTH {
                return None;
            }
            w
        }
        _ => return None,
    })
}

thread_local! {
    /// [`flat_lower_bound`] by node address.
    static LOWER: RefCell<HashMap<usize, usize>> = RefCell::new(HashMap::default());
}

/// A lower bound on the width of any one-line rewrite of `e` (its flat text, counted from the
/// parts that are known; 0 when nothing is). A rewrite that must stay on one line cannot fit a
/// shape narrower than this, so the printer need not try it.
pub fn flat_lower_bound(e: &Expr) -> usize {
    if NO_MEMO.with(|c| c.get() > 0) {
        return 0;
    }
    if let Some(w) = plain_width(e) {
        return w;
    }
    let key = e as *const Expr as usize;
    if let Some(hit) = LOWER.with(|m| m.borrow().get(&key).copied()) {
        return hit;
    }
    let list = |items: &mut dyn Iterator<Item = &Expr>| {
        let (mut w, mut n) = (0usize, 0usize);
        for i in items {
            w += flat_lower_bound(i);
            n += 1;
        }
        w + 2 * n.saturating_sub(1)
    };
    let w = match e {
        Expr::Binary(b) => {
            flat_lower_bound(&b.left) + pairs::op_str(&b.op).len() + 2 + flat_lower_bound(&b.right)
        }
        Expr::Paren(p) => flat_lower_bound(innermost(&p.expr)) + 2,
        Expr::Unary(u) => flat_lower_bound(&u.expr) + 1,
        Expr::Reference(r) => flat_lower_bound(&r.expr) + 1,
        Expr::Call(c) => flat_lower_bound(&c.func) + 2 + list(&mut c.args.iter()),
        Expr::MethodCall(m) => {
            flat_lower_bound(&m.receiver)
                + m.method.to_string().len()
                + 3
                + list(&mut m.args.iter())
        }
        Expr::Array(a) => 2 + list(&mut a.elems.iter()),
        Expr::Tuple(t) => 2 + list(&mut t.elems.iter()),
        Expr::Index(i) => flat_lower_bound(&i.expr) + flat_lower_bound(&i.index) + 2,
        Expr::Try(t) => flat_lower_bound(&t.expr) + 1,
        _ => 0,
    };
    LOWER.with(|m| m.borrow_mut().insert(key, w));
    w
}

/// Writes the one-line text of a plain expression.
fn write_plain(e: &Expr, out: &mut String) {
    use std::fmt::Write;
    match e {
        // Straight into `out` (a `String` never fails to take text).
        Expr::Lit(l) => match &l.lit {
            syn::Lit::Int(i) => {
                let _ = write!(out, "{}", i.token());
            }
            syn::Lit::Float(f) => {
                let _ = write!(out, "{}", f.token());
            }
            other => out.push_str(&lit_text(other)),
        },
        Expr::Path(p) => match types::simple_ident(&p.path) {
            Some(i) if p.qself.is_none() => {
                let _ = write!(out, "{i}");
            }
            _ => out.push_str(&types::expr_path(p)),
        },
        Expr::Paren(p) => {
            out.push('(');
            write_plain(innermost(&p.expr), out);
            out.push(')');
        }
        Expr::Unary(u) => {
            out.push_str(match u.op {
                syn::UnOp::Neg(_) => "-",
                syn::UnOp::Not(_) => "!",
                _ => "*",
            });
            write_plain(&u.expr, out);
        }
        Expr::Reference(r) => {
            out.push('&');
            write_plain(&r.expr, out);
        }
        Expr::Binary(b) => {
            write_plain(&b.left, out);
            out.push(' ');
            out.push_str(pairs::op_str(&b.op));
            out.push(' ');
            write_plain(&b.right, out);
        }
        Expr::Index(i) => {
            write_plain(&i.expr, out);
            out.push('[');
            write_plain(&i.index, out);
            out.push(']');
        }
        Expr::Field(f) => {
            write_plain(&f.base, out);
            if let syn::Member::Named(n) = &f.member {
                out.push('.');
                out.push_str(&n.to_string());
            }
        }
        Expr::Cast(c) => {
            write_plain(&c.expr, out);
            out.push_str(" as ");
            out.push_str(&types::ty_flat(&c.ty));
        }
        Expr::MethodCall(m) => {
            write_plain(&m.receiver, out);
            out.push('.');
            out.push_str(&m.method.to_string());
            out.push_str("()");
        }
        _ => unreachable!("only plain expressions"),
    }
}

/// rustfmt's `format_expr`; `statement`: the expression is a statement of a block.
pub fn format_expr(e: &Expr, statement: bool, shape: Shape) -> Option<String> {
    if matches!(e, Expr::Lit(_) | Expr::Path(_) | Expr::Macro(_)) || NO_MEMO.with(|c| c.get() > 0) {
        return format_expr_uncached(e, statement, shape);
    }
    if let Some(w) = plain_width(e)
        && w <= shape.width
    {
        let mut out = String::with_capacity(w);
        write_plain(e, &mut out);
        return Some(out);
    }
    let key: Key = (
        e as *const Expr as usize,
        statement,
        shape.width,
        shape.indent.block,
        shape.indent.alignment,
        shape.offset,
        overflow::FORCE_ONE_LINE_CHAIN.with(|c| c.get()),
        inside_macro(),
    );
    if let Some(hit) = MEMO.with(|m| m.borrow().get(&key).cloned()) {
        return hit;
    }
    let r = format_expr_uncached(e, statement, shape);
    MEMO.with(|m| m.borrow_mut().insert(key, r.clone()));
    r
}

fn format_expr_uncached(e: &Expr, statement: bool, shape: Shape) -> Option<String> {
    match e {
        Expr::Lit(l) => literal(&l.lit, shape),
        Expr::Path(p) => Some(types::expr_path(p)),
        Expr::Binary(b) => pairs::binary(b, shape),
        Expr::Unary(u) => {
            let op = match u.op {
                syn::UnOp::Neg(_) => "-",
                syn::UnOp::Not(_) => "!",
                _ => "*",
            };
            unary_prefix(op, &u.expr, shape)
        }
        Expr::Reference(r) => {
            let op = if r.mutability.is_some() { "&mut " } else { "&" };
            unary_prefix(op, &r.expr, shape)
        }
        Expr::Paren(p) => paren(&p.expr, shape),
        Expr::Call(c) => {
            let callee = expr(&c.func, shape)?;
            call(&callee, c.args.iter().collect(), shape)
        }
        Expr::MethodCall(_) | Expr::Field(_) | Expr::Try(_) => chains::chain(e, shape),
        Expr::Index(i) => index(&i.expr, &i.index, shape),
        Expr::Array(a) => overflow::brackets("", a.elems.iter().map(Arg::Expr).collect(), shape),
        Expr::Repeat(r) => pairs::rewrite_pair(
            |s| expr(&r.expr, s),
            |s| expr(&r.len, s),
            ("[", "; ", "]"),
            shape,
            false,
        ),
        Expr::Tuple(t) => {
            let items: Vec<Arg> = t.elems.iter().map(Arg::Expr).collect();
            let singleton = items.len() == 1;
            overflow::List {
                ident: "",
                items,
                prefix: "(",
                suffix: ")",
                item_max_width: super::FN_CALL_WIDTH,
                force_trailing: if singleton {
                    Some(Trailing::Always)
                } else if inside_macro() {
                    Some(Trailing::Never)
                } else {
                    None
                },
                kind: Kind::Call,
            }
            .rewrite(shape)
        }
        Expr::Struct(s) => struct_lit(s, shape),
        Expr::Cast(c) => pairs::rewrite_pair(
            |s| expr(&c.expr, s),
            |s| types::ty(&c.ty, s),
            ("", " as ", ""),
            shape,
            true,
        ),
        Expr::Closure(c) => closure(c, shape),
        Expr::Macro(m) => mac(&m.mac, shape),
        Expr::Return(r) => match &r.expr {
            None => Some("return".into()),
            Some(x) => unary_prefix("return ", x, shape),
        },
        Expr::Break(b) => match &b.expr {
            None => Some("break".into()),
            Some(x) => unary_prefix("break ", x, shape),
        },
        Expr::Continue(_) => Some("continue".into()),
        Expr::Assign(a) => assignment(&a.left, "=", &a.right, shape),
        Expr::Block(b) if b.label.is_none() => {
            if statement {
                stmts::block_with_prefix("", &b.block, shape)
            } else {
                block_expr(&b.block, shape)
            }
        }
        Expr::Unsafe(b) => stmts::block_with_prefix("unsafe ", &b.block, shape),
        Expr::If(i) => if_expr(i, statement, shape),
        Expr::Match(m) => match_expr(m, shape),
        Expr::ForLoop(f) => for_loop(f, shape),
        Expr::Range(r) => range(r, shape),
        Expr::Let(l) => {
            let pat = types::pat(&l.pat, shape.offset_left(4)?)?;
            let lhs = format!("let {pat} =");
            stmts::assign_rhs(lhs, &l.expr, shape)
        }
        _ => Some(flat(e)),
    }
}

/// Tokens printed on one line (a construct outside the generator's grammar).
pub fn flat(e: &impl ToTokens) -> String {
    e.to_token_stream().to_string()
}

/// A literal's source text.
fn lit_text(l: &syn::Lit) -> String {
    match l {
        syn::Lit::Int(i) => i.token().to_string(),
        syn::Lit::Float(f) => f.token().to_string(),
        other => other.to_token_stream().to_string(),
    }
}

fn literal(l: &syn::Lit, shape: Shape) -> Option<String> {
    let s = lit_text(l);
    match l {
        // rustfmt (edition 2024, `format_strings = false`) never breaks a string.
        syn::Lit::Str(_) => Some(s),
        _ => wrap_str(s, shape),
    }
}

pub fn unary_prefix(prefix: &str, e: &Expr, shape: Shape) -> Option<String> {
    let shape = shape.offset_left(prefix.len())?;
    expr(e, shape).map(|r| format!("{prefix}{r}"))
}

fn paren(mut sub: &Expr, shape: Shape) -> Option<String> {
    while let Expr::Paren(p) = sub {
        sub = &p.expr;
    }
    let sub_shape = shape.offset_left(1)?.sub_width(1)?;
    let s = expr(sub, sub_shape)?;
    Some(format!("({s})"))
}

fn index(e: &Expr, idx: &Expr, shape: Shape) -> Option<String> {
    let expr_str = expr(e, shape)?;
    let offset = last_line_width(&expr_str) + 1;
    let rhs_overhead = shape.rhs_overhead();
    let index_shape = if expr_str.contains('\n') {
        Shape::legacy(MAX_WIDTH, shape.indent)
            .offset_left(offset)
            .and_then(|s| s.sub_width(1 + rhs_overhead))
    } else {
        shape.offset_left(offset).and_then(|s| s.sub_width(1))
    };
    let orig = index_shape.and_then(|s| expr(idx, s));
    if let Some(index_str) = &orig
        && !index_str.contains('\n')
    {
        return Some(format!("{expr_str}[{index_str}]"));
    }
    // Try the index on the next line.
    let indent = shape.indent.block_indent();
    let new_shape = Shape::indented(indent)
        .offset_left(1)?
        .sub_width(1 + rhs_overhead)?;
    match (orig, expr(idx, new_shape)) {
        (_, Some(new)) => Some(format!("{expr_str}{}[{new}]", indent.newline())),
        (Some(orig), None) => Some(format!("{expr_str}[{orig}]")),
        (None, None) => None,
    }
}

/// `callee(args)`.
pub fn call(callee: &str, args: Vec<&Expr>, shape: Shape) -> Option<String> {
    overflow::List {
        ident: callee,
        items: args.into_iter().map(Arg::Expr).collect(),
        prefix: "(",
        suffix: ")",
        item_max_width: super::FN_CALL_WIDTH,
        force_trailing: inside_macro().then_some(Trailing::Never),
        kind: Kind::Call,
    }
    .rewrite(shape)
}

fn assignment(lhs: &Expr, op: &str, rhs: &Expr, shape: Shape) -> Option<String> {
    let lhs_shape = shape.sub_width(op.len() + 1)?;
    let lhs_str = format!("{} {op}", expr(lhs, lhs_shape)?);
    stmts::assign_rhs(lhs_str, rhs, shape)
}

/// A block in expression position: on one line when it is a single expression that fits.
fn block_expr(b: &syn::Block, shape: Shape) -> Option<String> {
    if b.stmts.is_empty() {
        return Some("{}".into());
    }
    if let [syn::Stmt::Expr(e, None)] = b.stmts.as_slice()
        && let Some(s) = expr(e, shape.offset_left(0)?)
    {
        let result = format!("{{ {s} }}");
        if result.len() <= shape.width && !result.contains('\n') {
            return Some(result);
        }
    }
    stmts::block_with_prefix("", b, shape)
}

fn struct_lit(s: &syn::ExprStruct, shape: Shape) -> Option<String> {
    let path_str = types::path(&s.path, true);
    let has_rest = s.rest.is_some() || s.dot2_token.is_some();
    if s.fields.is_empty() && !has_rest {
        return Some(format!("{path_str} {{}}"));
    }
    let prefix_width = path_str.len() + 3;
    let v_shape = {
        let sh = shape.block_indent(TAB);
        Shape {
            width: MAX_WIDTH.saturating_sub(sh.indent.width()),
            ..sh
        }
    };
    let h_shape = shape
        .width
        .checked_sub(prefix_width + 2)
        .map(|w| Shape::legacy(w.min(STRUCT_LIT_WIDTH), shape.indent));
    let one_line_width = h_shape.map_or(0, |s| s.width);
    let mut items: Vec<Item> = s
        .fields
        .iter()
        .map(|f| field(f, v_shape.sub_width(1)?))
        .collect();
    if let Some(rest) = &s.rest {
        items.push(
            v_shape
                .offset_left(2)
                .and_then(|sh| expr(rest, sh))
                .map(|r| format!("..{r}")),
        );
    } else if s.dot2_token.is_some() {
        items.push(Some("..".into()));
    }
    let tactic = match h_shape {
        Some(h) => lists::definitive_tactic(&items, ListTactic::HorizontalVertical, h.width),
        None => Definitive::Vertical,
    };
    let nested_shape = match tactic {
        Definitive::Horizontal => h_shape?,
        _ => v_shape,
    };
    let mut fmt = ListFormatting::new(nested_shape, tactic);
    fmt.ends_with_newline = tactic == Definitive::Vertical;
    fmt.trailing = if (inside_macro() && !s.fields.trailing_punct()) || has_rest {
        Trailing::Never
    } else {
        Trailing::Vertical
    };
    let fields_str = lists::write_list(&items, &fmt)?;
    let vertical = fields_str.contains('\n') || fields_str.len() > one_line_width;
    let body = if vertical {
        format!(
            "{}{fields_str}{}",
            v_shape.indent.newline(),
            shape.indent.newline()
        )
    } else {
        format!(" {fields_str} ")
    };
    Some(format!("{path_str} {{{body}}}"))
}

fn field(f: &syn::FieldValue, shape: Shape) -> Option<String> {
    let name = match &f.member {
        syn::Member::Named(i) => i.to_string(),
        syn::Member::Unnamed(i) => i.index.to_string(),
    };
    if f.colon_token.is_none() {
        return Some(name);
    }
    let overhead = name.len() + 2;
    let rw = shape.offset_left(overhead).and_then(|s| expr(&f.expr, s));
    match rw {
        Some(e) => Some(format!("{name}: {e}")),
        None => {
            let expr_offset = shape.indent.block_indent();
            let e = expr(&f.expr, Shape::indented(expr_offset))?;
            Some(format!("{name}:{}{e}", expr_offset.newline()))
        }
    }
}

/// rustfmt's `is_simple_expr`.
pub fn is_simple_expr(e: &Expr) -> bool {
    match e {
        Expr::Lit(_) => true,
        Expr::Path(p) => p.qself.is_none() && p.path.segments.len() <= 1,
        Expr::Reference(r) => is_simple_expr(&r.expr),
        Expr::Cast(c) => is_simple_expr(&c.expr),
        Expr::Field(f) => is_simple_expr(&f.base),
        Expr::Try(t) => is_simple_expr(&t.expr),
        Expr::Unary(u) => is_simple_expr(&u.expr),
        Expr::Index(i) => is_simple_expr(&i.expr) && is_simple_expr(&i.index),
        Expr::Repeat(r) => is_simple_expr(&r.expr) && is_simple_expr(&r.len),
        _ => false,
    }
}

/// rustfmt's `can_be_overflowed_expr` (block indent style, no `overflow_delimited_expr`).
pub fn can_be_overflowed_expr(e: &Expr, len: usize) -> bool {
    match e {
        Expr::Match(_) => len == 1,
        Expr::If(_) | Expr::ForLoop(_) | Expr::Loop(_) | Expr::While(_) => false,
        Expr::Block(_) | Expr::Closure(_) | Expr::Unsafe(_) => true,
        Expr::Array(_) | Expr::Struct(_) => len == 1,
        Expr::Macro(_) => len == 1,
        Expr::Call(_) | Expr::MethodCall(_) | Expr::Tuple(_) => len == 1,
        Expr::Reference(r) => can_be_overflowed_expr(&r.expr, len),
        Expr::Try(t) => can_be_overflowed_expr(&t.expr, len),
        Expr::Unary(u) => can_be_overflowed_expr(&u.expr, len),
        Expr::Cast(c) => can_be_overflowed_expr(&c.expr, len),
        _ => false,
    }
}

pub fn is_method_call(e: &Expr) -> bool {
    match e {
        Expr::MethodCall(_) => true,
        Expr::Reference(r) => is_method_call(&r.expr),
        Expr::Cast(c) => is_method_call(&c.expr),
        Expr::Try(t) => is_method_call(&t.expr),
        Expr::Unary(u) => is_method_call(&u.expr),
        _ => false,
    }
}

pub fn is_nested_call(e: &Expr) -> bool {
    match e {
        Expr::Call(_) | Expr::Macro(_) => true,
        Expr::Reference(r) => is_nested_call(&r.expr),
        Expr::Try(t) => is_nested_call(&t.expr),
        Expr::Unary(u) => is_nested_call(&u.expr),
        Expr::Cast(c) => is_nested_call(&c.expr),
        _ => false,
    }
}

/// rustfmt's `is_block_expr`: whether the text of `e` ends in a block-like closing line.
pub fn is_block_expr(e: &Expr, repr: &str) -> bool {
    match e {
        Expr::Macro(_)
        | Expr::Call(_)
        | Expr::MethodCall(_)
        | Expr::Array(_)
        | Expr::Struct(_)
        | Expr::While(_)
        | Expr::If(_)
        | Expr::Block(_)
        | Expr::Unsafe(_)
        | Expr::Loop(_)
        | Expr::ForLoop(_)
        | Expr::Match(_) => repr.contains('\n'),
        Expr::Paren(p) => is_block_expr(&p.expr, repr),
        Expr::Binary(b) => is_block_expr(&b.right, repr),
        Expr::Index(i) => is_block_expr(&i.index, repr),
        Expr::Unary(u) => is_block_expr(&u.expr, repr),
        Expr::Try(t) => is_block_expr(&t.expr, repr),
        Expr::Closure(c) => is_block_expr(&c.body, repr),
        Expr::Lit(_) => repr.contains('\n') && super::trimmed_last_line_width(repr) <= TAB,
        _ => false,
    }
}

/// The condition part of a control-flow expression on one line (rustfmt's `rewrite_cond`).
pub fn rewrite_cond(e: &Expr, shape: Shape) -> Option<String> {
    match e {
        Expr::Match(m) => {
            let s = shape.offset_left(6)?.sub_width(2)?;
            Some(format!("match {}", expr(&m.expr, s)?))
        }
        Expr::If(i) => {
            let s = shape.offset_left(3)?.sub_width(2)?;
            Some(format!("if {}", expr(&i.cond, s)?))
        }
        Expr::ForLoop(f) => {
            let p = types::pat(&f.pat, shape)?;
            Some(format!("for {p} in {}", expr(&f.expr, shape)?))
        }
        _ => None,
    }
}

fn closure_prefix(c: &syn::ExprClosure, shape: Shape) -> Option<(String, usize)> {
    let mut params = Vec::new();
    for p in &c.inputs {
        params.push(types::pat(p, shape)?);
    }
    let mover = if c.capture.is_some() { "move " } else { "" };
    let mut prefix = format!("{mover}|{}|", params.join(", "));
    if let syn::ReturnType::Type(_, t) = &c.output {
        prefix.push_str(" -> ");
        prefix.push_str(&types::ty(t, shape)?);
    }
    let extra = super::str_width(&prefix) + 1;
    Some((prefix, extra))
}

fn closure_allow_multi_line(e: &Expr) -> bool {
    match e {
        Expr::Match(_) | Expr::Block(_) | Expr::Unsafe(_) | Expr::Loop(_) | Expr::Struct(_) => true,
        Expr::Reference(r) => closure_allow_multi_line(&r.expr),
        Expr::Try(t) => closure_allow_multi_line(&t.expr),
        Expr::Unary(u) => closure_allow_multi_line(&u.expr),
        Expr::Cast(c) => closure_allow_multi_line(&c.expr),
        _ => false,
    }
}

fn closure_expr(body: &Expr, prefix: &str, shape: Shape) -> Option<String> {
    let veto_multiline = !closure_allow_multi_line(body) && !inside_macro();
    let rw = expr(body, shape)?;
    if veto_multiline && rw.contains('\n') {
        return None;
    }
    Some(format!("{prefix} {rw}"))
}

fn closure_with_block(body: &Expr, prefix: &str, shape: Shape) -> Option<String> {
    let block = stmts::block_of_expr(body, shape)?;
    Some(format!("{prefix} {block}"))
}

fn closure(c: &syn::ExprClosure, shape: Shape) -> Option<String> {
    let (prefix, extra) = closure_prefix(c, shape)?;
    let body_shape = shape.offset_left(extra)?;
    if let Expr::Block(b) = &*c.body {
        if b.block.stmts.is_empty() {
            return Some(format!("{prefix} {{}}"));
        }
        if matches!(c.output, syn::ReturnType::Default)
            && !inside_macro()
            && let [syn::Stmt::Expr(inner, None)] = b.block.stmts.as_slice()
            && let Some(r) = closure_expr(inner, &prefix, body_shape)
        {
            return Some(r);
        }
        let block = stmts::block_with_prefix("", &b.block, body_shape)?;
        return Some(format!("{prefix} {block}"));
    }
    closure_expr(&c.body, &prefix, body_shape)
        .or_else(|| closure_with_block(&c.body, &prefix, body_shape))
}

/// rustfmt's `rewrite_last_closure`: the closure as the overflowing last argument.
pub fn rewrite_last_closure(e: &Expr, shape: Shape) -> Option<String> {
    let Expr::Closure(c) = e else { return None };
    let mut body: &Expr = &c.body;
    if let Expr::Block(b) = body
        && !inside_macro()
        && let [syn::Stmt::Expr(inner, None)] = b.block.stmts.as_slice()
    {
        body = inner;
    }
    let (prefix, extra) = closure_prefix(c, shape)?;
    if prefix.contains('\n') {
        return None;
    }
    let body_shape = shape.offset_left(extra)?;
    if matches!(
        body,
        Expr::If(_) | Expr::ForLoop(_) | Expr::While(_) | Expr::Loop(_)
    ) {
        return closure_with_block(body, &prefix, body_shape);
    }
    let multi_cond = rewrite_cond(body, body_shape)
        .is_some_and(|cond| cond.contains('\n') || cond.len() > body_shape.width);
    if multi_cond {
        return closure_with_block(body, &prefix, body_shape);
    }
    closure(c, shape)
}

fn mac(m: &syn::Macro, shape: Shape) -> Option<String> {
    without_memo(|| mac_uncached(m, shape))
}

fn mac_uncached(m: &syn::Macro, shape: Shape) -> Option<String> {
    let name = format!("{}!", types::path(&m.path, false));
    let m_tokens = &m.tokens;
    if let syn::MacroDelimiter::Bracket(_) = m.delimiter
        && let Ok(r) =
            syn::parse2::<syn::ExprRepeat>(quote::quote!([#m_tokens]).into_iter().collect())
    {
        // `vec![x; n]` (rustfmt's `handle_vec_semi`).
        let lhs = expr(&r.expr, shape)?;
        let rhs = expr(&r.len, shape)?;
        let one = format!("{name}[{lhs}; {rhs}]");
        if !one.contains('\n') && one.len() <= shape.width {
            return Some(one);
        }
        let nested = shape.block_indent(TAB).with_max_width();
        let lhs = expr(&r.expr, nested.sub_width(2)?)?;
        let rhs = expr(&r.len, nested)?;
        let ni = nested.indent.newline();
        return Some(format!(
            "{name}[{ni}{lhs};{ni}{rhs}{}]",
            shape.indent.newline()
        ));
    }
    let parser = syn::punctuated::Punctuated::<Expr, syn::Token![,]>::parse_terminated;
    let args = syn::parse::Parser::parse2(parser, m.tokens.clone()).ok();
    let Some(args) = args else {
        return Some(flat(m));
    };
    let trailing = args.trailing_punct();
    let items: Vec<&Expr> = args.iter().collect();
    match m.delimiter {
        syn::MacroDelimiter::Bracket(_) => {
            if items.is_empty() {
                return Some(format!("{name}[]"));
            }
            overflow::brackets(&name, items.into_iter().map(Arg::Expr).collect(), shape)
        }
        syn::MacroDelimiter::Paren(_) => {
            if items.is_empty() {
                return Some(format!("{name}()"));
            }
            let old = INSIDE_MACRO.with(|c| c.replace(true));
            let r = overflow::List {
                ident: &name,
                items: items.into_iter().map(Arg::Expr).collect(),
                prefix: "(",
                suffix: ")",
                item_max_width: super::FN_CALL_WIDTH,
                force_trailing: Some(if trailing {
                    Trailing::Always
                } else {
                    Trailing::Never
                }),
                kind: Kind::Macro,
            }
            .rewrite(shape);
            INSIDE_MACRO.with(|c| c.set(old));
            r
        }
        syn::MacroDelimiter::Brace(_) => Some(flat(m)),
    }
}

fn single_expr_block(b: &syn::Block) -> Option<&Expr> {
    match b.stmts.as_slice() {
        [syn::Stmt::Expr(e, None)] => Some(e),
        _ => None,
    }
}

fn if_expr(i: &syn::ExprIf, statement: bool, shape: Shape) -> Option<String> {
    // The one-line form `if c { a } else { b }` (sub-expressions only).
    if !statement
        && let Some((_, else_e)) = &i.else_branch
        && let Expr::Block(else_b) = &**else_e
        && let (Some(a), Some(b)) = (
            single_expr_block(&i.then_branch),
            single_expr_block(&else_b.block),
        )
    {
        let cond = expr(&i.cond, shape.infinite_width());
        let a = expr(a, shape.infinite_width());
        let b = expr(b, shape.infinite_width());
        if let (Some(c), Some(a), Some(b)) = (cond, a, b) {
            let s = format!("if {c} {{ {a} }} else {{ {b} }}");
            if !s.contains('\n') && s.len() <= shape.width.min(super::SINGLE_LINE_IF_ELSE_MAX_WIDTH)
            {
                return Some(s);
            }
        }
    }
    let mut result = format!("if {}", control_cond(&i.cond, false, shape)?);
    result.push_str(&stmts::block_with_prefix("", &i.then_branch, shape)?);
    let mut else_branch = &i.else_branch;
    while let Some((_, e)) = else_branch {
        match &**e {
            Expr::If(inner) => {
                result.push_str(&format!(
                    " else if {}",
                    control_cond(&inner.cond, true, shape)?
                ));
                result.push_str(&stmts::block_with_prefix("", &inner.then_branch, shape)?);
                else_branch = &inner.else_branch;
            }
            Expr::Block(b) => {
                result.push_str(" else ");
                result.push_str(&stmts::block_with_prefix("", &b.block, shape)?);
                break;
            }
            _ => return None,
        }
    }
    Some(result)
}

/// rustfmt's `ControlFlow::rewrite_cond` for `if`: the condition and the separator before the
/// block (` ` or, when the condition breaks and does not end in closing delimiters, a newline).
fn control_cond(cond: &Expr, nested_if: bool, shape: Shape) -> Option<String> {
    let fresh = Shape {
        width: MAX_WIDTH.saturating_sub(shape.used_width()),
        ..shape
    };
    let constr = if nested_if {
        fresh.offset_left(7)?
    } else {
        fresh
    };
    let offset = 3;
    let cond_shape = constr.offset_left(offset)?;
    let text = match cond {
        Expr::Let(l) => {
            let pat = types::pat(&l.pat, cond_shape.offset_left(4)?.sub_width(2)?)?;
            stmts::assign_rhs(format!("let {pat} ="), &l.expr, cond_shape)?
        }
        c => expr(c, cond_shape)?,
    };
    let one_line_budget = MAX_WIDTH.saturating_sub(constr.used_width() + offset + 2);
    let force_newline_brace = (text.contains('\n') || text.len() > one_line_budget)
        && (!super::last_line_extendable(&text) || last_line_offsetted(shape.used_width(), &text));
    let sep = if force_newline_brace {
        shape.indent.block_only().newline()
    } else {
        " ".to_string()
    };
    Some(format!("{text}{sep}"))
}

fn last_line_offsetted(start_column: usize, s: &str) -> bool {
    let mut leading = 0;
    for c in s.chars().rev() {
        match c {
            '\n' => break,
            _ if c.is_whitespace() => leading += 1,
            _ => leading = 0,
        }
    }
    leading > start_column
}

fn for_loop(f: &syn::ExprForLoop, shape: Shape) -> Option<String> {
    let p = types::pat(&f.pat, shape)?;
    let head_shape = shape.offset_left(4 + p.len() + 4)?.sub_width(2)?;
    let it = expr(&f.expr, head_shape)?;
    let body = stmts::block_with_prefix("", &f.body, shape)?;
    Some(format!("for {p} in {it} {body}"))
}

fn range(r: &syn::ExprRange, shape: Shape) -> Option<String> {
    let op = match r.limits {
        syn::RangeLimits::HalfOpen(_) => "..",
        syn::RangeLimits::Closed(_) => "..=",
    };
    let a = match &r.start {
        Some(s) => expr(s, shape)?,
        None => String::new(),
    };
    let b = match &r.end {
        Some(s) => expr(s, shape)?,
        None => String::new(),
    };
    wrap_str(format!("{a}{op}{b}"), shape)
}

fn match_expr(m: &syn::ExprMatch, shape: Shape) -> Option<String> {
    let cond_shape = shape.offset_left(6)?.sub_width(2)?;
    let cond = expr(&m.expr, cond_shape)?;
    if m.arms.is_empty() {
        return Some(format!("match {cond} {{}}"));
    }
    let nested = Shape::indented(shape.indent.block_indent());
    let mut result = format!("match {cond} {{");
    for (i, arm) in m.arms.iter().enumerate() {
        result.push_str(&nested.indent.newline());
        result.push_str(&match_arm(arm, nested, i + 1 == m.arms.len())?);
    }
    result.push_str(&shape.block().indent.newline());
    result.push('}');
    Some(result)
}

fn flattenable_block(e: &Expr) -> Option<&Expr> {
    match e {
        Expr::Block(b) if b.label.is_none() => single_expr_block(&b.block),
        _ => None,
    }
}

fn can_flatten_block_around_this(e: &Expr) -> bool {
    match e {
        Expr::If(_) | Expr::ForLoop(_) | Expr::While(_) => false,
        Expr::Loop(_)
        | Expr::Match(_)
        | Expr::Block(_)
        | Expr::Closure(_)
        | Expr::Array(_)
        | Expr::Call(_)
        | Expr::MethodCall(_)
        | Expr::Macro(_)
        | Expr::Struct(_)
        | Expr::Tuple(_) => true,
        Expr::Reference(r) => can_flatten_block_around_this(&r.expr),
        Expr::Try(t) => can_flatten_block_around_this(&t.expr),
        Expr::Unary(u) => can_flatten_block_around_this(&u.expr),
        Expr::Index(i) => can_flatten_block_around_this(&i.expr),
        Expr::Cast(c) => can_flatten_block_around_this(&c.expr),
        _ => false,
    }
}

fn match_arm(arm: &syn::Arm, shape: Shape, _is_last: bool) -> Option<String> {
    let pats = types::pat(&arm.pat, shape.sub_width(5)?)?;
    // flatten_arm_body
    let (extend, body): (bool, &Expr) = match flattenable_block(&arm.body) {
        Some(inner) => (can_flatten_block_around_this(inner), inner),
        None => (can_flatten_block_around_this(&arm.body), &arm.body),
    };
    let is_block = matches!(body, Expr::Block(_));
    let is_empty_block = matches!(body, Expr::Block(b) if b.block.stmts.is_empty());
    let comma = if is_block { "" } else { "," };
    let combine_orig = |b: &str| Some(format!("{pats} => {b}{comma}"));
    let next_line_indent = if !is_block || is_empty_block {
        shape.indent.block_indent()
    } else {
        shape.indent
    };
    let combine_next_line = |b: &str| {
        if is_block {
            return Some(format!("{pats} =>{}{b}{comma}", next_line_indent.newline()));
        }
        let semi = if matches!(body, Expr::Return(_) | Expr::Break(_) | Expr::Continue(_)) {
            ";"
        } else {
            ""
        };
        Some(format!(
            "{pats} => {{{}{b}{semi}{}}}",
            next_line_indent.newline(),
            shape.indent.newline()
        ))
    };
    let extra = overflow::extra_offset(&pats, shape);
    let orig_shape = shape
        .offset_left(extra + 4)
        .and_then(|s| s.sub_width(comma.len()));
    let orig = match orig_shape {
        Some(bs) => {
            let rw = format_expr(body, true, bs);
            match &rw {
                Some(b) if is_block || (!b.contains('\n') && super::str_width(b) <= bs.width) => {
                    return combine_orig(b);
                }
                _ => rw,
            }
        }
        None => None,
    };
    let orig_budget = orig_shape.map_or(0, |s| s.width);
    let next = format_expr(body, true, Shape::indented(next_line_indent));
    match (orig, next) {
        (Some(o), Some(n)) if stmts::prefer_next_line(&o, &n) => combine_next_line(&n),
        (Some(o), _) if extend && first_line_width(&o) <= orig_budget => combine_orig(&o),
        (Some(o), Some(n)) if o.contains('\n') => combine_next_line(&n),
        (None, Some(n)) => combine_next_line(&n),
        (None, None) => None,
        (Some(o), _) => combine_orig(&o),
    }
}
