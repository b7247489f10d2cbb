//! rustfmt's list layout (`lists.rs`) without comments: choosing horizontal, vertical or mixed
//! for a list of already rewritten items, and writing it.

use super::shape::Shape;
use super::str_width;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListTactic {
    HorizontalVertical,
    LimitedHorizontalVertical(usize),
    Mixed,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Definitive {
    Horizontal,
    Vertical,
    Mixed,
    /// `write!(f, "…", args)`: the first `n` arguments stay on the first line.
    SpecialMacro(usize),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trailing {
    Always,
    Never,
    Vertical,
}

/// One rewritten item (`None`: the rewrite failed).
pub type Item = Option<String>;

pub fn item_width(item: &Item) -> usize {
    item.as_deref().map_or(0, str_width)
}

fn is_multiline(item: &Item) -> bool {
    item.as_deref().is_some_and(|s| s.contains('\n'))
}

/// rustfmt's `definitive_tactic` with the comma separator.
pub fn definitive_tactic(items: &[Item], tactic: ListTactic, width: usize) -> Definitive {
    let limit = match tactic {
        ListTactic::LimitedHorizontalVertical(limit) => width.min(limit),
        ListTactic::Mixed | ListTactic::HorizontalVertical => width,
    };
    let total: usize = items.iter().map(item_width).sum();
    let real_total = total + 2 * items.len().saturating_sub(1);
    if real_total <= limit && !items.iter().any(is_multiline) {
        Definitive::Horizontal
    } else if tactic == ListTactic::Mixed {
        Definitive::Mixed
    } else {
        Definitive::Vertical
    }
}

pub struct ListFormatting {
    pub tactic: Definitive,
    pub trailing: Trailing,
    pub shape: Shape,
    pub ends_with_newline: bool,
    /// Use lists: an item with `::` starts a new line in mixed layout.
    pub nested: bool,
}

impl ListFormatting {
    pub fn new(shape: Shape, tactic: Definitive) -> ListFormatting {
        ListFormatting {
            tactic,
            trailing: Trailing::Vertical,
            shape,
            ends_with_newline: true,
            nested: false,
        }
    }
    fn needs_trailing_separator(&self) -> bool {
        match self.trailing {
            Trailing::Always => true,
            Trailing::Vertical => self.tactic == Definitive::Vertical,
            Trailing::Never => false,
        }
    }
}

/// rustfmt's `write_list` with `,` after each item (comments never occur in generated code).
pub fn write_list(items: &[Item], fmt: &ListFormatting) -> Option<String> {
    let tactic = fmt.tactic;
    let mut trailing = fmt.needs_trailing_separator();
    let mut result = String::with_capacity(128);
    let mut line_len = 0;
    let indent_str = fmt.shape.indent.spaces();
    let mut prev_nested_import = false;
    for (i, item) in items.iter().enumerate() {
        let inner = item.as_deref()?;
        let first = i == 0;
        let last = i + 1 == items.len();
        let mut separate = !last || trailing;
        let sep_len = usize::from(separate);
        if inner.is_empty() {
            continue;
        }
        match tactic {
            Definitive::Horizontal if !first => result.push(' '),
            Definitive::SpecialMacro(before) => {
                if i == 0 {
                } else if i < before {
                    result.push(' ');
                } else if i <= before + 1 {
                    result.push('\n');
                    result.push_str(&indent_str);
                } else {
                    result.push(' ');
                }
            }
            Definitive::Vertical if !first && !result.is_empty() => {
                result.push('\n');
                result.push_str(&indent_str);
            }
            Definitive::Mixed => {
                let total_width = str_width(inner) + sep_len;
                if (line_len > 0 && line_len + 1 + total_width > fmt.shape.width)
                    || (fmt.nested && (prev_nested_import || (!first && inner.contains("::"))))
                {
                    result.push('\n');
                    result.push_str(&indent_str);
                    line_len = 0;
                    if fmt.ends_with_newline {
                        trailing = true;
                    }
                } else if line_len > 0 {
                    result.push(' ');
                    line_len += 1;
                }
                if last && fmt.ends_with_newline {
                    separate = fmt.trailing != Trailing::Never;
                }
                line_len += total_width;
            }
            _ => {}
        }
        result.push_str(inner);
        if separate {
            result.push(',');
        }
        prev_nested_import = fmt.nested && inner.contains("::");
    }
    Some(result)
}
