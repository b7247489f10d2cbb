//! A printer that lays out the generated Rust exactly as `rustfmt` (default configuration,
//! edition 2024) would, without running it.
//!
//! The generator emits a small grammar (modules, structs, enums, impls, functions whose bodies
//! are long `let` chains of arithmetic, arrays, calls, method chains, matches); this module ports
//! rustfmt's rules for exactly those constructs, from the syn tree: try a rewrite on one line,
//! fall back to the broken layouts in rustfmt's order of preference, with rustfmt's width
//! heuristics (`fn_call_width` 60, `array_width` 60, `chain_width` 60, `struct_lit_width` 18, …).
//! Each part is a port of the rustfmt source file of the same name, so a difference found by the
//! exactness test (`tests/codegen_current.rs`) can be traced to the rule it comes from.
//!
//! It is not a general formatter: a construct outside that grammar is printed on one line (still
//! valid Rust), and the exactness test reports it.

mod chains;
mod exprs;
mod items;
mod lists;
mod overflow;
mod pairs;
mod shape;
mod stmts;
#[cfg(test)]
mod tests;
mod types;

pub use items::{file, impl_fn};

/// rustfmt's `max_width`.
pub const MAX_WIDTH: usize = 100;
/// rustfmt's `tab_spaces`.
pub const TAB: usize = 4;
/// The `use_small_heuristics = "Default"` widths for `max_width = 100`.
pub const FN_CALL_WIDTH: usize = 60;
pub const STRUCT_LIT_WIDTH: usize = 18;
pub const STRUCT_VARIANT_WIDTH: usize = 35;
pub const ARRAY_WIDTH: usize = 60;
pub const CHAIN_WIDTH: usize = 60;
pub const SINGLE_LINE_IF_ELSE_MAX_WIDTH: usize = 50;
pub const SHORT_ARRAY_ELEMENT_WIDTH_THRESHOLD: usize = 10;

/// Display width as rustfmt measures it (`unicode-width`): combining marks take no column.
pub fn str_width(s: &str) -> usize {
    if s.is_ascii() {
        return s.len();
    }
    s.chars()
        .filter(|&c| !matches!(c as u32, 0x300..=0x36F | 0x20D0..=0x20FF | 0xFE20..=0xFE2F))
        .count()
}

pub fn first_line_width(s: &str) -> usize {
    str_width(s.split('\n').next().unwrap_or(""))
}

pub fn last_line_width(s: &str) -> usize {
    str_width(s.rsplit('\n').next().unwrap_or(""))
}

pub fn trimmed_last_line_width(s: &str) -> usize {
    str_width(s.rsplit('\n').next().unwrap_or("").trim())
}

pub fn is_single_line(s: &str) -> bool {
    !s.contains('\n')
}

pub fn count_newlines(s: &str) -> usize {
    s.bytes().filter(|&b| b == b'\n').count()
}

pub fn first_line_ends_with(s: &str, c: char) -> bool {
    s.split('\n').next().is_some_and(|l| l.ends_with(c))
}

/// rustfmt's `filtered_str_fits`: the first line within the shape's width, the others within
/// `max_width`, the last within the shape's right edge.
pub fn fits(s: &str, shape: shape::Shape) -> bool {
    if s.is_empty() {
        return true;
    }
    if first_line_width(s) > shape.width {
        return false;
    }
    if is_single_line(s) {
        return true;
    }
    if s.split('\n').skip(1).any(|l| str_width(l) > MAX_WIDTH) {
        return false;
    }
    last_line_width(s) <= shape.used_width() + shape.width
}

pub fn wrap_str(s: String, shape: shape::Shape) -> Option<String> {
    fits(&s, shape).then_some(s)
}

/// rustfmt's `last_line_extendable`: the last line is only closing delimiters (and `?`).
pub fn last_line_extendable(s: &str) -> bool {
    if s.ends_with("\"#") {
        return true;
    }
    for c in s.chars().rev() {
        match c {
            '(' | ')' | ']' | '}' | '?' | '>' => continue,
            '\n' => break,
            _ if c.is_whitespace() => continue,
            _ => return false,
        }
    }
    true
}
