//! Items (rustfmt's `items.rs`, `imports.rs`, `attr.rs`, `visitor.rs`): modules, `use`, structs,
//! enums, impls, functions with their signatures, constants, and the attributes and doc comments
//! above them. Items are one per line group; `print` adds the blank lines between them.

use super::exprs::flat;
use super::lists::{self, Definitive, Item, ListFormatting, ListTactic, Trailing};
use super::shape::{Indent, Shape};
use super::stmts::{self, stmts_text};
use super::types::{self, ty_flat};
use super::{MAX_WIDTH, STRUCT_VARIANT_WIDTH, TAB, str_width};
use syn::{Attribute, Visibility};

/// A whole file: its items, each at column 0, one per line group.
pub fn file(f: &syn::File) -> String {
    super::exprs::clear_memo();
    let out = file_text(f);
    super::exprs::clear_memo();
    out
}

fn file_text(f: &syn::File) -> String {
    let mut out = String::new();
    for a in &f.attrs {
        out.push_str(&attr(a));
        out.push('\n');
    }
    for item in &f.items {
        out.push_str(&item_text(item, Indent::new(0, 0)));
        out.push('\n');
    }
    out
}

/// One method at block indent `indent` (its first line not indented).
pub fn impl_fn(f: &syn::ImplItemFn, indent: usize) -> String {
    let indent = Indent::new(indent, 0);
    super::exprs::clear_memo();
    let mut out = attrs_text(&f.attrs, indent);
    out.push_str(&fn_text(&f.vis, &f.sig, Some(&f.block), indent));
    super::exprs::clear_memo();
    out
}

fn vis(v: &Visibility) -> String {
    match v {
        Visibility::Public(_) => "pub ".into(),
        Visibility::Restricted(r) => {
            let p = types::path(&r.path, false);
            if r.in_token.is_some() {
                format!("pub(in {p}) ")
            } else {
                format!("pub({p}) ")
            }
        }
        Visibility::Inherited => String::new(),
    }
}

/// The attributes of an item, each followed by a newline and the indent.
fn attrs_text(attrs: &[Attribute], indent: Indent) -> String {
    let mut out = String::new();
    for a in attrs {
        out.push_str(&attr(a));
        out.push_str(&indent.newline());
    }
    out
}

fn attr(a: &Attribute) -> String {
    let inner = matches!(a.style, syn::AttrStyle::Inner(_));
    if let syn::Meta::NameValue(nv) = &a.meta
        && nv.path.is_ident("doc")
        && let syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Str(s),
            ..
        }) = &nv.value
    {
        let doc = s.value();
        let mark = if inner { "//!" } else { "///" };
        return format!("{mark}{}", doc.trim_end_matches(' '));
    }
    let bang = if inner { "!" } else { "" };
    format!("#{bang}[{}]", meta(&a.meta))
}

fn meta(m: &syn::Meta) -> String {
    match m {
        syn::Meta::Path(p) => types::path(p, false),
        syn::Meta::List(l) => {
            let parser = syn::punctuated::Punctuated::<syn::Meta, syn::Token![,]>::parse_terminated;
            match syn::parse::Parser::parse2(parser, l.tokens.clone()) {
                Ok(nested) => {
                    let parts: Vec<String> = nested.iter().map(meta).collect();
                    format!("{}({})", types::path(&l.path, false), parts.join(", "))
                }
                Err(_) => format!("{}({})", types::path(&l.path, false), l.tokens),
            }
        }
        syn::Meta::NameValue(nv) => {
            format!("{} = {}", types::path(&nv.path, false), flat(&nv.value))
        }
    }
}

/// One item at `indent` (its first line not indented).
pub fn item_text(item: &syn::Item, indent: Indent) -> String {
    use syn::Item as I;
    let (attrs, body) = match item {
        I::Mod(m) => (&m.attrs, mod_text(m, indent)),
        I::Use(u) => (&u.attrs, use_text(u, indent)),
        I::Struct(s) => (&s.attrs, struct_text(s, indent)),
        I::Enum(e) => (&e.attrs, enum_text(e, indent)),
        I::Impl(i) => (&i.attrs, impl_text(i, indent)),
        I::Fn(f) => (&f.attrs, fn_text(&f.vis, &f.sig, Some(&f.block), indent)),
        I::Const(c) => (
            &c.attrs,
            const_text(&vis(&c.vis), "const", &c.ident, &c.ty, &c.expr, indent),
        ),
        I::Static(s) => {
            let kw = if matches!(s.mutability, syn::StaticMutability::Mut(_)) {
                "static mut"
            } else {
                "static"
            };
            (
                &s.attrs,
                const_text(&vis(&s.vis), kw, &s.ident, &s.ty, &s.expr, indent),
            )
        }
        I::Type(t) => (
            &t.attrs,
            format!(
                "{}type {}{} = {};",
                vis(&t.vis),
                t.ident,
                generics(&t.generics),
                ty_flat(&t.ty)
            ),
        ),
        I::Macro(m) => {
            let name = types::path(&m.mac.path, false);
            let semi = if m.semi_token.is_some() { ";" } else { "" };
            (&m.attrs, format!("{name}!({}){semi}", m.mac.tokens))
        }
        other => return flat(other),
    };
    let mut out = attrs_text(attrs, indent);
    out.push_str(&body);
    out
}

fn mod_text(m: &syn::ItemMod, indent: Indent) -> String {
    let head = format!("{}mod {}", vis(&m.vis), m.ident);
    let Some((_, items)) = &m.content else {
        return format!("{head};");
    };
    if items.is_empty() {
        return format!("{head} {{}}");
    }
    let inner = indent.block_indent();
    let mut out = format!("{head} {{");
    for item in items {
        out.push_str(&inner.newline());
        out.push_str(&item_text(item, inner));
    }
    out.push_str(&indent.newline());
    out.push('}');
    out
}

fn use_text(u: &syn::ItemUse, indent: Indent) -> String {
    let prefix = format!("{}use ", vis(&u.vis));
    let leading = if u.leading_colon.is_some() { "::" } else { "" };
    let shape = Shape::indented(indent)
        .offset_left(prefix.len() + leading.len())
        .and_then(|s| s.sub_width(1))
        .unwrap_or(Shape::indented(indent));
    format!("{prefix}{leading}{};", use_tree(&u.tree, shape))
}

fn use_tree(t: &syn::UseTree, shape: Shape) -> String {
    match t {
        syn::UseTree::Path(p) => {
            let head = format!("{}::", p.ident);
            let rest_shape = shape.offset_left(head.len()).unwrap_or(shape);
            format!("{head}{}", use_tree(&p.tree, rest_shape))
        }
        syn::UseTree::Name(n) => n.ident.to_string(),
        syn::UseTree::Rename(r) => format!("{} as {}", r.ident, r.rename),
        syn::UseTree::Glob(_) => "*".into(),
        syn::UseTree::Group(g) => use_list(g, shape),
    }
}

/// rustfmt's `rewrite_nested_use_tree`.
fn use_list(g: &syn::UseGroup, shape: Shape) -> String {
    let nested_shape = shape
        .block_indent(TAB)
        .with_max_width()
        .sub_width(1)
        .unwrap_or(shape);
    let items: Vec<Item> = g
        .items
        .iter()
        .map(|t| Some(use_tree(t, nested_shape)))
        .collect();
    let has_nested_list = g.items.iter().any(|t| {
        let mut t = t;
        while let syn::UseTree::Path(p) = t {
            t = &p.tree;
        }
        matches!(t, syn::UseTree::Group(_))
    });
    let remaining_width = if has_nested_list {
        0
    } else {
        shape.width.saturating_sub(2)
    };
    let tactic = lists::definitive_tactic(&items, ListTactic::Mixed, remaining_width);
    let ends_with_newline = tactic != Definitive::Horizontal;
    let mut fmt = ListFormatting::new(nested_shape, tactic);
    fmt.trailing = if ends_with_newline {
        Trailing::Vertical
    } else {
        Trailing::Never
    };
    fmt.ends_with_newline = ends_with_newline;
    fmt.nested = has_nested_list;
    let list = lists::write_list(&items, &fmt).unwrap_or_default();
    if list.contains('\n') || list.len() > remaining_width || tactic == Definitive::Vertical {
        format!(
            "{{\n{}{list}\n{}}}",
            nested_shape.indent.spaces(),
            shape.indent.spaces()
        )
    } else {
        format!("{{{list}}}")
    }
}

fn generics(g: &syn::Generics) -> String {
    if g.params.is_empty() {
        return String::new();
    }
    let params: Vec<String> = g
        .params
        .iter()
        .map(|p| match p {
            syn::GenericParam::Type(t) => {
                if t.bounds.is_empty() {
                    t.ident.to_string()
                } else {
                    format!("{}: {}", t.ident, types::bounds(&t.bounds))
                }
            }
            syn::GenericParam::Const(c) => format!("const {}: {}", c.ident, ty_flat(&c.ty)),
            syn::GenericParam::Lifetime(l) => l.lifetime.to_string(),
        })
        .collect();
    format!("<{}>", params.join(", "))
}

fn where_clause(g: &syn::Generics, indent: Indent) -> String {
    let Some(w) = &g.where_clause else {
        return String::new();
    };
    if w.predicates.is_empty() {
        return String::new();
    }
    let inner = indent.block_indent();
    let mut out = format!("{}where", indent.newline());
    for p in &w.predicates {
        out.push_str(&inner.newline());
        let text = match p {
            syn::WherePredicate::Type(t) => {
                format!("{}: {}", ty_flat(&t.bounded_ty), types::bounds(&t.bounds))
            }
            other => flat(other),
        };
        out.push_str(&text);
        out.push(',');
    }
    out
}

fn fn_param(a: &syn::FnArg) -> String {
    match a {
        syn::FnArg::Receiver(r) => {
            let mut out = String::new();
            match &r.kind {
                syn::ReceiverKind::Typed(_, t) => return format!("self: {}", ty_flat(t)),
                syn::ReceiverKind::Reference(_, l, m) => {
                    out.push('&');
                    if let Some(l) = l {
                        out.push_str(&l.to_string());
                        out.push(' ');
                    }
                    if m.is_some() {
                        out.push_str("mut ");
                    }
                }
                _ => {}
            }
            if r.mutability.is_some() {
                out.push_str("mut ");
            }
            out.push_str("self");
            out
        }
        syn::FnArg::Typed(t) => format!("{}: {}", types::pat_flat(&t.pat), ty_flat(&t.ty)),
    }
}

/// A function: the signature on one line when it fits with ` {`, else one parameter per line.
fn fn_text(
    v: &Visibility,
    sig: &syn::Signature,
    body: Option<&syn::Block>,
    indent: Indent,
) -> String {
    let mut head = vis(v);
    if sig.constness.is_some() {
        head.push_str("const ");
    }
    if matches!(sig.safety, syn::Safety::Unsafe(_)) {
        head.push_str("unsafe ");
    }
    if let Some(abi) = &sig.abi {
        head.push_str("extern ");
        if let Some(name) = &abi.name {
            head.push_str(&format!("\"{}\" ", name.value()));
        }
    }
    head.push_str("fn ");
    head.push_str(&sig.ident.to_string());
    head.push_str(&generics(&sig.generics));
    let params: Vec<String> = sig.inputs.iter().map(fn_param).collect();
    // rustfmt's `FnRetTy` rewrite: `-> ` then the type, first at the indent (to learn whether
    // it breaks), then again after the parameters.
    let ret_at = |shape: Shape| match &sig.output {
        syn::ReturnType::Default => Some(String::new()),
        syn::ReturnType::Type(_, t) => {
            types::ty(t, shape.offset_left(3)?).map(|r| format!(" -> {r}"))
        }
    };
    let ret = ret_at(Shape::indented(indent)).unwrap_or_default();
    let multi_line_ret = ret.contains('\n');
    let wc = where_clause(&sig.generics, indent);
    // rustfmt's `compute_budgets_for_params`: the room for the parameters on the first line.
    let ret_len = if multi_line_ret {
        0
    } else {
        ret.len().saturating_sub(1)
    };
    let overhead = if ret_len == 0 { 2 } else { 3 };
    let brace = match body {
        None => 1,
        Some(_) if wc.is_empty() => 2,
        Some(_) => 0,
    };
    let used = indent.width() + str_width(&head) + ret_len + overhead + brace;
    let one_line_budget = MAX_WIDTH.saturating_sub(used);
    let params_width: usize =
        params.iter().map(|p| str_width(p)).sum::<usize>() + 2 * params.len().saturating_sub(1);
    let mut out = if params.is_empty()
        || (!multi_line_ret && one_line_budget > 0 && params_width <= one_line_budget)
    {
        format!("{head}({}){ret}", params.join(", "))
    } else {
        let inner = indent.block_indent();
        let mut s = format!("{head}(");
        for p in &params {
            s.push_str(&inner.newline());
            s.push_str(p);
            s.push(',');
        }
        s.push_str(&indent.newline());
        s.push(')');
        if multi_line_ret {
            let lw = super::last_line_width(&s) + 1;
            let again = Shape::indented(indent).offset_left(lw).and_then(ret_at);
            s.push_str(&again.unwrap_or(ret));
        } else {
            s.push_str(&ret);
        }
        s
    };
    out.push_str(&wc);
    match body {
        None => out.push(';'),
        Some(b) => {
            // rustfmt's `rewrite_fn_before_block`: the last line's width (its indent included
            // when the signature is broken) plus ` {` against the block's width.
            let last = if out.contains('\n') {
                super::last_line_width(&out)
            } else {
                str_width(&out)
            };
            if wc.is_empty() && last + 2 <= MAX_WIDTH - indent.width() {
                out.push(' ');
            } else {
                out.push_str(&indent.newline());
            }
            if b.stmts.is_empty() {
                out.push_str("{}");
            } else {
                out.push('{');
                out.push_str(&stmts_text(&b.stmts, indent.block_indent()));
                out.push_str(&indent.newline());
                out.push('}');
            }
        }
    }
    out
}

fn const_text(
    vis: &str,
    kw: &str,
    ident: &syn::Ident,
    ty: &syn::Type,
    e: &syn::Expr,
    indent: Indent,
) -> String {
    let lhs = format!("{vis}{kw} {ident}: {} =", ty_flat(ty));
    let shape = Shape::indented(indent)
        .sub_width(1)
        .unwrap_or(Shape::indented(indent));
    let text =
        stmts::assign_rhs(lhs.clone(), e, shape).unwrap_or_else(|| format!("{lhs} {}", flat(e)));
    format!("{text};")
}

fn fields_named(fields: &syn::FieldsNamed, indent: Indent) -> Vec<String> {
    fields
        .named
        .iter()
        .map(|f| {
            let mut s = attrs_text(&f.attrs, indent);
            s.push_str(&format!(
                "{}{}: {}",
                vis(&f.vis),
                f.ident.as_ref().map(|i| i.to_string()).unwrap_or_default(),
                ty_flat(&f.ty)
            ));
            s
        })
        .collect()
}

/// The opening brace after a struct's or enum's header (`pub struct Name`), as rustfmt's
/// `format_generics` places it: on the header's line unless `overhead` (` {`, or ` {}` for an
/// empty body) would pass `max_width` counted from the header's start — the header's width
/// without its indentation, so a header a little past the margin still keeps its brace.
/// Only for headers without generics or `where` (the generator's), whose brace rule is this one.
fn brace_after_header(head: &str, overhead: usize, indent: Indent) -> String {
    if MAX_WIDTH < str_width(head) + overhead {
        format!("{}{{", indent.newline())
    } else {
        " {".to_string()
    }
}

fn struct_text(s: &syn::ItemStruct, indent: Indent) -> String {
    let head = format!("{}struct {}{}", vis(&s.vis), s.ident, generics(&s.generics));
    match &s.fields {
        syn::Fields::Unit => format!("{head};"),
        syn::Fields::Unnamed(u) => {
            let f: Vec<String> = u
                .unnamed
                .iter()
                .map(|f| format!("{}{}", vis(&f.vis), ty_flat(&f.ty)))
                .collect();
            format!("{head}({});", f.join(", "))
        }
        syn::Fields::Named(n) => {
            if n.named.is_empty() {
                return format!("{head}{}}}", brace_after_header(&head, 3, indent));
            }
            let inner = indent.block_indent();
            let mut out = format!("{head}{}", brace_after_header(&head, 2, indent));
            for f in fields_named(n, inner) {
                out.push_str(&inner.newline());
                out.push_str(&f);
                out.push(',');
            }
            out.push_str(&indent.newline());
            out.push('}');
            out
        }
    }
}

fn enum_text(e: &syn::ItemEnum, indent: Indent) -> String {
    let head = format!("{}enum {}{}", vis(&e.vis), e.ident, generics(&e.generics));
    if e.variants.is_empty() {
        return format!("{head}{}}}", brace_after_header(&head, 3, indent));
    }
    let inner = indent.block_indent();
    let mut out = format!("{head}{}", brace_after_header(&head, 2, indent));
    for v in &e.variants {
        out.push_str(&inner.newline());
        out.push_str(&attrs_text(&v.attrs, inner));
        out.push_str(&v.ident.to_string());
        match &v.fields {
            syn::Fields::Unit => {}
            syn::Fields::Unnamed(u) => {
                let f: Vec<String> = u.unnamed.iter().map(|f| ty_flat(&f.ty)).collect();
                out.push_str(&format!("({})", f.join(", ")));
            }
            syn::Fields::Named(n) => {
                let one: Vec<String> = n
                    .named
                    .iter()
                    .map(|f| {
                        format!(
                            "{}: {}",
                            f.ident.as_ref().map(|i| i.to_string()).unwrap_or_default(),
                            ty_flat(&f.ty)
                        )
                    })
                    .collect();
                let one = one.join(", ");
                let has_attrs = n.named.iter().any(|f| !f.attrs.is_empty());
                if !has_attrs && str_width(&one) <= STRUCT_VARIANT_WIDTH {
                    out.push_str(&format!(" {{ {one} }}"));
                } else {
                    let deeper = inner.block_indent();
                    out.push_str(" {");
                    for f in fields_named(n, deeper) {
                        out.push_str(&deeper.newline());
                        out.push_str(&f);
                        out.push(',');
                    }
                    out.push_str(&inner.newline());
                    out.push('}');
                }
            }
        }
        if let Some((_, d)) = &v.discriminant {
            out.push_str(&format!(" = {}", flat(d)));
        }
        out.push(',');
    }
    out.push_str(&indent.newline());
    out.push('}');
    out
}

fn impl_text(i: &syn::ItemImpl, indent: Indent) -> String {
    let (head, brace) = impl_header(i, indent);
    if i.items.is_empty() {
        return format!("{head} {{}}");
    }
    let inner = indent.block_indent();
    let mut out = format!("{head}{brace}");
    for item in &i.items {
        out.push_str(&inner.newline());
        out.push_str(&impl_item(item, inner));
    }
    out.push_str(&indent.newline());
    out.push('}');
    out
}

/// An impl's header and the text that opens its body, as rustfmt's `format_impl_ref_and_type`
/// lays them out (edition 2024): `impl Trait for Type {` when the type fits the budget left
/// after `impl Trait for ` and ` {` (measured from the header's start, not the margin), else the
/// type on its own line, one level deeper, after `for `, with the brace on a line of its own.
/// When the type does not fit there either, rustfmt keeps the item as written: one line.
fn impl_header(i: &syn::ItemImpl, indent: Indent) -> (String, String) {
    let mut head = String::from("impl");
    head.push_str(&generics(&i.generics));
    if let Some((path, _)) = &i.trait_ {
        head.push(' ');
        head.push_str(&types::path(path, false));
    }
    let ty = ty_flat(&i.self_ty);
    let for_ = if i.trait_.is_some() { "for " } else { "" };
    let where_ = where_clause(&i.generics, indent);
    let one_line = format!("{head} {for_}{ty}{where_}");
    if !where_.is_empty() {
        return (one_line, " {".to_string());
    }
    // `used_space + 1` of rustfmt: the header, ` for`, ` {` and the space before the type.
    let used = str_width(&head) + for_.len() + 2 + 1;
    if str_width(&ty) <= MAX_WIDTH.saturating_sub(used) {
        return (one_line, " {".to_string());
    }
    let deeper = indent.block_indent();
    let line_start = deeper.width() + for_.len();
    if str_width(&ty) > MAX_WIDTH.saturating_sub(line_start) {
        return (one_line, " {".to_string());
    }
    (
        format!("{head}{}{for_}{ty}", deeper.newline()),
        format!("{}{{", indent.newline()),
    )
}

fn impl_item(item: &syn::ImplItem, indent: Indent) -> String {
    use syn::ImplItem as I;
    let (attrs, body) = match item {
        I::Fn(f) => (&f.attrs, fn_text(&f.vis, &f.sig, Some(&f.block), indent)),
        I::Const(c) => (
            &c.attrs,
            const_text(&vis(&c.vis), "const", &c.ident, &c.ty, &c.expr, indent),
        ),
        I::Type(t) => (
            &t.attrs,
            format!("{}type {} = {};", vis(&t.vis), t.ident, ty_flat(&t.ty)),
        ),
        I::Macro(m) => {
            let name = types::path(&m.mac.path, false);
            let semi = if m.semi_token.is_some() { ";" } else { "" };
            (&m.attrs, format!("{name}!({}){semi}", m.mac.tokens))
        }
        other => return flat(other),
    };
    let mut out = attrs_text(attrs, indent);
    out.push_str(&body);
    out
}
