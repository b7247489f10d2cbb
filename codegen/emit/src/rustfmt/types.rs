//! Paths, types, generic arguments and patterns, as rustfmt prints them on one line (the
//! generator's are short); tuple and struct patterns go through the list layout when long.

use super::exprs::{self, flat};
use super::overflow::{self, Arg};
use super::shape::Shape;
use super::{MAX_WIDTH, wrap_str};
use quote::ToTokens;
use syn::{GenericArgument, Pat, PathArguments, Type};

pub fn expr_path(p: &syn::ExprPath) -> String {
    match &p.qself {
        None => path(&p.path, true),
        Some(q) => qualified(q, &p.path, true),
    }
}

fn qualified(q: &syn::QSelf, p: &syn::Path, expr: bool) -> String {
    let mut out = format!("<{}", ty_flat(&q.ty));
    let segs: Vec<_> = p.segments.iter().collect();
    if q.position > 0 {
        out.push_str(" as ");
        if p.leading_colon.is_some() {
            out.push_str("::");
        }
        let head: Vec<String> = segs[..q.position]
            .iter()
            .map(|s| segment(s, false))
            .collect();
        out.push_str(&head.join("::"));
    }
    out.push_str(">::");
    let tail: Vec<String> = segs[q.position..]
        .iter()
        .map(|s| segment(s, expr))
        .collect();
    out.push_str(&tail.join("::"));
    out
}

/// The identifier of a path that is only one (`x`, `theta`): most paths the generator prints,
/// written without building the path's text piece by piece.
pub fn simple_ident(p: &syn::Path) -> Option<&syn::Ident> {
    match (p.leading_colon, p.segments.first()) {
        (None, Some(s)) if p.segments.len() == 1 && s.arguments.is_none() => Some(&s.ident),
        _ => None,
    }
}

/// A path; `expr`: in expression position (generic arguments with `::<`).
pub fn path(p: &syn::Path, expr: bool) -> String {
    if let Some(i) = simple_ident(p) {
        return i.to_string();
    }
    let mut out = String::new();
    if p.leading_colon.is_some() {
        out.push_str("::");
    }
    for (i, s) in p.segments.iter().enumerate() {
        if i > 0 {
            out.push_str("::");
        }
        out.push_str(&segment(s, expr));
    }
    out
}

fn segment(s: &syn::PathSegment, expr: bool) -> String {
    let mut out = s.ident.to_string();
    match &s.arguments {
        PathArguments::None => {}
        PathArguments::AngleBracketed(a) => {
            if expr || a.colon2_token.is_some() {
                out.push_str("::");
            }
            out.push_str(&generic_args(a));
        }
        PathArguments::Parenthesized(p) => {
            let ins: Vec<String> = p.inputs.iter().map(|a| ty_flat(&a.ty)).collect();
            out.push('(');
            out.push_str(&ins.join(", "));
            out.push(')');
            if let syn::ReturnType::Type(_, t) = &p.output {
                out.push_str(" -> ");
                out.push_str(&ty_flat(t));
            }
        }
    }
    out
}

pub fn generic_args(a: &syn::AngleBracketedGenericArguments) -> String {
    let args: Vec<String> = a
        .args
        .iter()
        .map(|g| match g {
            GenericArgument::Type(t) => ty_flat(t),
            GenericArgument::Lifetime(l) => l.to_string(),
            GenericArgument::Const(e) => const_arg(e),
            GenericArgument::AssocType(a) => format!("{} = {}", a.ident, ty_flat(&a.ty)),
            other => flat(other),
        })
        .collect();
    format!("<{}>", args.join(", "))
}

fn const_arg(e: &syn::Expr) -> String {
    exprs::without_memo(|| const_arg_uncached(e))
}

fn const_arg_uncached(e: &syn::Expr) -> String {
    match e {
        syn::Expr::Block(b) => format!(
            "{{ {} }}",
            exprs::expr(
                &syn::Expr::Block(b.clone()),
                Shape::indented(super::shape::Indent::new(0, 0)).infinite_width()
            )
            .map(|s| s
                .trim_start_matches("{ ")
                .trim_end_matches(" }")
                .to_string())
            .unwrap_or_else(|| flat(b))
        ),
        other => exprs::expr(
            other,
            Shape::indented(super::shape::Indent::new(0, 0)).infinite_width(),
        )
        .unwrap_or_else(|| flat(other)),
    }
}

/// A type laid out in `shape`: generic arguments and tuples break as lists (rustfmt's
/// `rewrite_with_angle_brackets` and `rewrite_tuple`).
pub fn ty(t: &Type, shape: Shape) -> Option<String> {
    match t {
        Type::Path(p) if p.qself.is_none() => {
            let mut out = String::new();
            if p.path.leading_colon.is_some() {
                out.push_str("::");
            }
            for (i, s) in p.path.segments.iter().enumerate() {
                if i > 0 {
                    out.push_str("::");
                }
                let seg_shape = shape.offset_left(out.len())?;
                let ident = s.ident.to_string();
                match &s.arguments {
                    PathArguments::AngleBracketed(a) if !a.args.is_empty() => {
                        let args_shape = seg_shape.offset_left(ident.len())?;
                        let list = overflow::List {
                            ident: "",
                            items: a.args.iter().map(Arg::Generic).collect(),
                            prefix: "<",
                            suffix: ">",
                            item_max_width: super::MAX_WIDTH,
                            force_trailing: None,
                            kind: overflow::Kind::Call,
                        }
                        .rewrite(args_shape)?;
                        out.push_str(&ident);
                        if a.colon2_token.is_some() {
                            out.push_str("::");
                        }
                        out.push_str(&list);
                    }
                    _ => out.push_str(&segment(s, false)),
                }
            }
            Some(out)
        }
        Type::Tuple(tt) => {
            if tt.elems.is_empty() {
                return Some("()".into());
            }
            let singleton = tt.elems.len() == 1;
            overflow::List {
                ident: "",
                items: tt.elems.iter().map(Arg::Ty).collect(),
                prefix: "(",
                suffix: ")",
                item_max_width: super::FN_CALL_WIDTH,
                force_trailing: singleton.then_some(super::lists::Trailing::Always),
                kind: overflow::Kind::Call,
            }
            .rewrite(shape)
        }
        Type::Reference(r) => {
            let mut prefix = String::from("&");
            if let Some(l) = &r.lifetime {
                prefix.push_str(&l.to_string());
                prefix.push(' ');
            }
            if r.mutability.is_some() {
                prefix.push_str("mut ");
            }
            let inner = ty(&r.elem, shape.offset_left(prefix.len())?)?;
            Some(prefix + &inner)
        }
        _ => wrap_str(ty_flat(t), shape),
    }
}

/// One generic argument in `shape`.
pub fn generic_arg(g: &GenericArgument, shape: Shape) -> Option<String> {
    match g {
        GenericArgument::Type(t) => ty(t, shape),
        GenericArgument::Lifetime(l) => Some(l.to_string()),
        GenericArgument::Const(e) => Some(const_arg(e)),
        other => Some(flat(other)),
    }
}

/// rustfmt's `can_be_overflowed_type`.
pub fn can_be_overflowed_type(t: &Type, len: usize) -> bool {
    match t {
        Type::Tuple(_) => len == 1,
        Type::Reference(r) => can_be_overflowed_type(&r.elem, len),
        Type::Ptr(p) => can_be_overflowed_type(&p.elem, len),
        _ => false,
    }
}

/// A type on one line.
pub fn ty_flat(t: &Type) -> String {
    match t {
        Type::Path(p) => match &p.qself {
            None => path(&p.path, false),
            Some(q) => qualified(q, &p.path, false),
        },
        Type::Reference(r) => {
            let mut out = String::from("&");
            if let Some(l) = &r.lifetime {
                out.push_str(&l.to_string());
                out.push(' ');
            }
            if r.mutability.is_some() {
                out.push_str("mut ");
            }
            out.push_str(&ty_flat(&r.elem));
            out
        }
        Type::Array(a) => format!("[{}; {}]", ty_flat(&a.elem), const_arg(&a.len)),
        Type::Slice(s) => format!("[{}]", ty_flat(&s.elem)),
        Type::Tuple(t) => {
            let elems: Vec<String> = t.elems.iter().map(ty_flat).collect();
            if elems.len() == 1 {
                format!("({},)", elems[0])
            } else {
                format!("({})", elems.join(", "))
            }
        }
        Type::Paren(p) => format!("({})", ty_flat(&p.elem)),
        Type::Ptr(p) => {
            let m = if matches!(p.mutability, syn::PointerMutability::Mut(_)) {
                "mut"
            } else {
                "const"
            };
            format!("*{m} {}", ty_flat(&p.elem))
        }
        Type::Never(_) => "!".into(),
        Type::Infer(_) => "_".into(),
        Type::ImplTrait(i) => format!("impl {}", bounds(&i.bounds)),
        Type::TraitObject(o) => format!("dyn {}", bounds(&o.bounds)),
        other => flat(other),
    }
}

pub fn bounds<'a>(b: impl IntoIterator<Item = &'a syn::TypeParamBound>) -> String {
    let parts: Vec<String> = b
        .into_iter()
        .map(|b| match b {
            syn::TypeParamBound::Trait(t) => {
                let q = if t.maybe.is_some() { "?" } else { "" };
                format!("{q}{}", path(&t.path, false))
            }
            syn::TypeParamBound::Lifetime(l) => l.to_string(),
            other => flat(other),
        })
        .collect();
    parts.join(" + ")
}

/// A pattern; tuple and tuple-struct patterns use the list layout.
pub fn pat(p: &Pat, shape: Shape) -> Option<String> {
    match p {
        Pat::Tuple(t) => {
            let items: Vec<Arg> = t.elems.iter().map(Arg::Pat).collect();
            if items.is_empty() {
                return Some("()".into());
            }
            // rustfmt's `rewrite_tuple_pat` bounds the one-line form by `max_width`, not by
            // `fn_call_width` as calls are.
            overflow::parens_within("", items, shape, MAX_WIDTH)
        }
        Pat::TupleStruct(t) => {
            let name = path(&t.path, false);
            let items: Vec<Arg> = t.elems.iter().map(Arg::Pat).collect();
            overflow::parens_within(&name, items, shape, MAX_WIDTH)
        }
        _ => wrap_str(pat_flat(p), shape),
    }
}

/// rustfmt's `can_be_overflowed_pat`.
pub fn can_be_overflowed_pat(p: &Pat, len: usize) -> bool {
    match p {
        Pat::Tuple(_) | Pat::TupleStruct(_) | Pat::Struct(_) => len == 1,
        Pat::Reference(r) => can_be_overflowed_pat(&r.pat, len),
        Pat::Lit(_) => len == 1,
        _ => false,
    }
}

pub fn pat_flat(p: &Pat) -> String {
    match p {
        Pat::Ident(i) => {
            let mut out = String::new();
            if i.by_ref.is_some() {
                out.push_str("ref ");
            }
            if i.mutability.is_some() {
                out.push_str("mut ");
            }
            out.push_str(&i.ident.to_string());
            if let Some((_, sub)) = &i.subpat {
                out.push_str(" @ ");
                out.push_str(&pat_flat(sub));
            }
            out
        }
        Pat::Wild(_) => "_".into(),
        Pat::Rest(_) => "..".into(),
        Pat::Lit(l) => l.lit.to_token_stream().to_string(),
        Pat::Path(p) => expr_path(p),
        Pat::Tuple(t) => {
            let e: Vec<String> = t.elems.iter().map(pat_flat).collect();
            if e.len() == 1 {
                format!("({},)", e[0])
            } else {
                format!("({})", e.join(", "))
            }
        }
        Pat::TupleStruct(t) => {
            let e: Vec<String> = t.elems.iter().map(pat_flat).collect();
            format!("{}({})", path(&t.path, false), e.join(", "))
        }
        Pat::Struct(s) => {
            let mut fields: Vec<String> = s
                .fields
                .iter()
                .map(|f| {
                    let name = match &f.member {
                        syn::Member::Named(i) => i.to_string(),
                        syn::Member::Unnamed(i) => i.index.to_string(),
                    };
                    if f.colon_token.is_none() {
                        pat_flat(&f.pat)
                    } else {
                        format!("{name}: {}", pat_flat(&f.pat))
                    }
                })
                .collect();
            if s.rest.is_some() {
                fields.push("..".into());
            }
            let p = path(&s.path, false);
            if fields.is_empty() {
                format!("{p} {{}}")
            } else {
                format!("{p} {{ {} }}", fields.join(", "))
            }
        }
        Pat::Reference(r) => {
            let m = if r.mutability.is_some() { "mut " } else { "" };
            format!("&{m}{}", pat_flat(&r.pat))
        }
        Pat::Or(o) => {
            let c: Vec<String> = o.cases.iter().map(pat_flat).collect();
            c.join(" | ")
        }
        Pat::Type(t) => format!("{}: {}", pat_flat(&t.pat), ty_flat(&t.ty)),
        other => flat(other),
    }
}
