//! rustfmt's `overflow.rs`: the items of a call, an array, a tuple or a macro, on one line, with
//! the last item overflowing (`f(a, |x| {` … `})`, `SVector::from([` … `])`), or one per line.

use super::exprs::{self, can_be_overflowed_expr, is_method_call, is_nested_call, is_simple_expr};
use super::lists::{self, Definitive, Item, ListFormatting, ListTactic, Trailing};
use super::shape::Shape;
use super::{TAB, count_newlines, first_line_width, last_line_width};
use std::cell::Cell;

thread_local! {
    /// rustfmt's `force_one_line_chain`: set while a method-call chain is tried as the
    /// overflowing last argument, where it may not break.
    pub static FORCE_ONE_LINE_CHAIN: Cell<bool> = const { Cell::new(false) };
}

/// One item of a delimited list.
#[derive(Clone, Copy)]
pub enum Arg<'a> {
    Expr(&'a syn::Expr),
    Pat(&'a syn::Pat),
    Ty(&'a syn::Type),
    Generic(&'a syn::GenericArgument),
}

impl Arg<'_> {
    fn rewrite(&self, shape: Shape) -> Option<String> {
        match self {
            Arg::Expr(e) => exprs::expr(e, shape),
            Arg::Pat(p) => super::types::pat(p, shape),
            Arg::Ty(t) => super::types::ty(t, shape),
            Arg::Generic(g) => super::types::generic_arg(g, shape),
        }
    }
    fn expr(&self) -> Option<&syn::Expr> {
        match self {
            Arg::Expr(e) => Some(e),
            _ => None,
        }
    }
    fn is_simple(&self) -> bool {
        self.expr().is_some_and(is_simple_expr)
    }
    fn can_be_overflowed(&self, len: usize) -> bool {
        match self {
            Arg::Expr(e) => can_be_overflowed_expr(e, len),
            Arg::Pat(p) => super::types::can_be_overflowed_pat(p, len),
            Arg::Ty(t) => super::types::can_be_overflowed_type(t, len),
            Arg::Generic(syn::GenericArgument::Type(t)) => {
                super::types::can_be_overflowed_type(t, len)
            }
            Arg::Generic(_) => false,
        }
    }
}

/// Where the list comes from (the special cases of rustfmt's `overflow.rs`).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Call,
    /// A function-like macro: `write!(f, "…", x)` keeps `f, "…"` on the first line.
    Macro,
}

const SPECIAL_MACROS: &[(&str, usize)] = &[
    ("eprint!", 0),
    ("eprintln!", 0),
    ("format!", 0),
    ("format_args!", 0),
    ("print!", 0),
    ("println!", 0),
    ("panic!", 0),
    ("unreachable!", 0),
    ("assert!", 1),
    ("debug_assert!", 1),
    ("write!", 1),
    ("writeln!", 1),
    ("assert_eq!", 2),
    ("assert_ne!", 2),
];

pub struct List<'a> {
    pub ident: &'a str,
    pub items: Vec<Arg<'a>>,
    pub prefix: &'static str,
    pub suffix: &'static str,
    pub item_max_width: usize,
    pub force_trailing: Option<Trailing>,
    pub kind: Kind,
}

/// `ident(items)`, as rustfmt's `rewrite_with_parens`, with items laid out on one line up to
/// `item_max_width` (calls use `fn_call_width`; rustfmt's tuple patterns pass `max_width`).
pub fn parens_within<'a>(
    ident: &'a str,
    items: Vec<Arg<'a>>,
    shape: Shape,
    item_max_width: usize,
) -> Option<String> {
    List {
        ident,
        items,
        prefix: "(",
        suffix: ")",
        item_max_width,
        force_trailing: None,
        kind: Kind::Call,
    }
    .rewrite(shape)
}

/// `ident[items]`, as rustfmt's `rewrite_with_square_brackets`.
pub fn brackets<'a>(ident: &'a str, items: Vec<Arg<'a>>, shape: Shape) -> Option<String> {
    List {
        ident,
        items,
        prefix: "[",
        suffix: "]",
        item_max_width: super::ARRAY_WIDTH,
        force_trailing: None,
        kind: Kind::Call,
    }
    .rewrite(shape)
}

impl<'a> List<'a> {
    pub fn rewrite(&self, shape: Shape) -> Option<String> {
        let used_width = extra_offset(self.ident, shape);
        let one_line_width = shape.width.saturating_sub(used_width + 2);
        let one_line_shape = shape
            .offset_left(last_line_width(self.ident) + 1)
            .and_then(|s| s.sub_width(1))
            .unwrap_or(Shape { width: 0, ..shape });
        let nested_shape = {
            let s = shape.block().block_indent(TAB).with_max_width();
            Shape {
                width: s.width.saturating_sub(1),
                ..s
            }
        };
        let ctx = Ctx {
            list: self,
            one_line_shape,
            nested_shape,
            one_line_width,
        };
        let (extendable, items_str) = ctx.rewrite_items()?;
        Some(ctx.wrap_items(&items_str, shape, extendable))
    }
}

struct Ctx<'a, 'b> {
    list: &'b List<'a>,
    one_line_shape: Shape,
    nested_shape: Shape,
    one_line_width: usize,
}

impl Ctx<'_, '_> {
    fn items(&self) -> &[Arg<'_>] {
        &self.list.items
    }

    fn rewrite_items(&self) -> Option<(bool, String)> {
        let mut list_items: Vec<Item> = self
            .items()
            .iter()
            .map(|i| i.rewrite(self.nested_shape))
            .collect();
        let tactic = self.try_overflow_last_item(&mut list_items);
        let trailing = self.list.force_trailing.unwrap_or(Trailing::Vertical);
        let ends_with_newline = matches!(tactic, Definitive::Vertical | Definitive::Mixed);
        let mut fmt = ListFormatting::new(self.nested_shape, tactic);
        fmt.trailing = trailing;
        fmt.ends_with_newline = ends_with_newline;
        lists::write_list(&list_items, &fmt).map(|s| (tactic == Definitive::Horizontal, s))
    }

    fn default_tactic(&self, list_items: &[Item]) -> Definitive {
        lists::definitive_tactic(
            list_items,
            ListTactic::LimitedHorizontalVertical(self.list.item_max_width),
            self.one_line_width,
        )
    }

    fn last_item_shape(&self, list_items: &[Item]) -> Option<Shape> {
        let items = self.items();
        if items.len() == 1 && !items[0].expr().is_some_and(is_nested_call) {
            return Some(self.one_line_shape);
        }
        let offset: usize = list_items[..list_items.len() - 1]
            .iter()
            .map(|i| 2 + lists::item_width(i))
            .sum();
        Shape {
            width: self.list.item_max_width.min(self.one_line_shape.width),
            ..self.one_line_shape
        }
        .offset_left(offset)
    }

    fn rewrite_last_item_with_overflow(
        &self,
        list_items: &mut [Item],
        shape: Shape,
    ) -> Option<String> {
        let last = *self.items().last()?;
        let rewrite = match last {
            Arg::Expr(e) => match e {
                syn::Expr::Closure(_) => {
                    let closures = self
                        .items()
                        .iter()
                        .filter(|a| matches!(a.expr(), Some(syn::Expr::Closure(_))))
                        .count();
                    if closures > 1 {
                        None
                    } else {
                        exprs::rewrite_last_closure(e, shape)
                    }
                }
                syn::Expr::If(_) | syn::Expr::ForLoop(_) | syn::Expr::Match(_) => {
                    let multi_line =
                        exprs::rewrite_cond(e, shape).is_some_and(|c| c.contains('\n'));
                    if multi_line {
                        None
                    } else {
                        exprs::expr(e, shape)
                    }
                }
                _ => exprs::expr(e, shape),
            },
            other => other.rewrite(shape),
        };
        let rewrite = rewrite?;
        let n = list_items.len();
        list_items[n - 1] = Some(rewrite.split('\n').next().unwrap_or("").to_owned());
        Some(rewrite)
    }

    fn try_overflow_last_item(&self, list_items: &mut [Item]) -> Definitive {
        let items = self.items();
        let n = items.len();
        let combine_arg_with_callee =
            n == 1 && items[0].expr().is_some() && self.list.ident.len() < TAB;
        let overflow_last =
            combine_arg_with_callee || items.last().is_some_and(|a| a.can_be_overflowed(n));
        let placeholder = if overflow_last {
            let old = FORCE_ONE_LINE_CHAIN.with(|c| c.get());
            if let Some(e) = items.last().and_then(|a| a.expr())
                && !combine_arg_with_callee
                && is_method_call(e)
            {
                FORCE_ONE_LINE_CHAIN.with(|c| c.set(true));
            }
            let result = self
                .last_item_shape(list_items)
                .and_then(|s| self.rewrite_last_item_with_overflow(list_items, s));
            FORCE_ONE_LINE_CHAIN.with(|c| c.set(old));
            result
        } else {
            None
        };

        let mut tactic = lists::definitive_tactic(
            list_items,
            ListTactic::LimitedHorizontalVertical(self.list.item_max_width),
            self.one_line_width,
        );

        match (overflow_last, tactic, placeholder) {
            (true, Definitive::Horizontal, Some(ref overflowed)) if n == 1 => {
                if count_newlines(overflowed) == 1 {
                    let rw = items[n - 1].rewrite(self.nested_shape);
                    let no_newline = rw.as_ref().is_some_and(|s| !s.contains('\n'));
                    list_items[n - 1] = if no_newline {
                        rw
                    } else {
                        Some(overflowed.clone())
                    };
                } else {
                    list_items[n - 1] = Some(overflowed.clone());
                }
            }
            (true, Definitive::Horizontal, placeholder @ Some(_)) => {
                list_items[n - 1] = placeholder;
            }
            _ if n > 0 => {
                list_items[n - 1] = items[n - 1].rewrite(self.nested_shape);
                if n == 1
                    && self.one_line_width != 0
                    && !list_items[0].as_deref().is_some_and(|s| s.contains('\n'))
                    && lists::item_width(&list_items[0]) <= self.one_line_width
                {
                    tactic = Definitive::Horizontal;
                } else {
                    tactic = self.default_tactic(list_items);
                    if tactic == Definitive::Vertical {
                        if let Some((all_simple, before)) = self.special_macro() {
                            let one_line = all_simple
                                && lists::definitive_tactic(
                                    &list_items[..before],
                                    ListTactic::HorizontalVertical,
                                    self.nested_shape.width,
                                ) == Definitive::Horizontal
                                && lists::definitive_tactic(
                                    &list_items[before + 1..],
                                    ListTactic::HorizontalVertical,
                                    self.nested_shape.width,
                                ) == Definitive::Horizontal;
                            if one_line {
                                tactic = Definitive::SpecialMacro(before);
                            }
                        } else if items.iter().all(Arg::is_simple)
                            && list_items.iter().all(|i| {
                                lists::item_width(i) <= super::SHORT_ARRAY_ELEMENT_WIDTH_THRESHOLD
                            })
                        {
                            tactic = Definitive::Mixed;
                        }
                    }
                }
            }
            _ => {}
        }
        tactic
    }

    /// rustfmt's `maybe_get_args_offset`.
    fn special_macro(&self) -> Option<(bool, usize)> {
        if self.list.kind != Kind::Macro {
            return None;
        }
        let &(_, before) = SPECIAL_MACROS.iter().find(|(s, _)| *s == self.list.ident)?;
        let items = self.items();
        let all_simple = items.len() > before
            && items[..before].iter().all(Arg::is_simple)
            && items[before + 1..].iter().all(Arg::is_simple);
        Some((all_simple, before))
    }

    fn wrap_items(&self, items_str: &str, shape: Shape, is_extendable: bool) -> String {
        let shape = Shape {
            width: shape.width.saturating_sub(last_line_width(self.list.ident)),
            ..shape
        };
        let extend_width = if items_str.is_empty() {
            2
        } else {
            first_line_width(items_str) + 1
        };
        let mut result = String::with_capacity(self.list.ident.len() + items_str.len() + 64);
        result.push_str(self.list.ident);
        result.push_str(self.list.prefix);
        if is_extendable && extend_width <= shape.width {
            result.push_str(items_str);
        } else {
            if !items_str.is_empty() {
                result.push_str(&self.nested_shape.indent.newline());
                result.push_str(items_str);
            }
            result.push_str(&shape.block().indent.newline());
        }
        result.push_str(self.list.suffix);
        result
    }
}

/// rustfmt's `extra_offset`: the width the text takes on its last line beyond the indent.
pub fn extra_offset(text: &str, shape: Shape) -> usize {
    match text.rfind('\n') {
        Some(idx) => text.len().saturating_sub(idx + 1 + shape.used_width()),
        None => text.len(),
    }
}
