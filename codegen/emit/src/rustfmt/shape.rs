//! rustfmt's `Shape`: the room a rewrite may use (width of the first line, the block indent of
//! the lines after it, and the column it starts at). Ported from rustfmt's `shape.rs`.

use super::{MAX_WIDTH, TAB};

#[derive(Clone, Copy, Debug)]
pub struct Indent {
    pub block: usize,
    pub alignment: usize,
}

impl Indent {
    pub fn new(block: usize, alignment: usize) -> Indent {
        Indent { block, alignment }
    }
    pub fn width(self) -> usize {
        self.block + self.alignment
    }
    pub fn block_indent(self) -> Indent {
        Indent::new(self.block + TAB, self.alignment)
    }
    pub fn block_only(self) -> Indent {
        Indent::new(self.block, 0)
    }
    /// `"\n"` and the indentation.
    pub fn newline(self) -> String {
        let mut s = String::with_capacity(self.width() + 1);
        s.push('\n');
        s.extend(std::iter::repeat_n(' ', self.width()));
        s
    }
    pub fn spaces(self) -> String {
        " ".repeat(self.width())
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Shape {
    pub width: usize,
    pub indent: Indent,
    pub offset: usize,
}

impl Shape {
    pub fn legacy(width: usize, indent: Indent) -> Shape {
        Shape {
            width,
            indent,
            offset: indent.alignment,
        }
    }
    pub fn indented(indent: Indent) -> Shape {
        Shape {
            width: MAX_WIDTH.saturating_sub(indent.width()),
            indent,
            offset: indent.alignment,
        }
    }
    pub fn with_max_width(self) -> Shape {
        Shape {
            width: MAX_WIDTH.saturating_sub(self.indent.width()),
            ..self
        }
    }
    pub fn block_indent(self, delta: usize) -> Shape {
        if self.indent.alignment == 0 {
            Shape {
                width: self.width,
                indent: Indent::new(self.indent.block + delta, 0),
                offset: 0,
            }
        } else {
            Shape {
                width: self.width,
                indent: Indent::new(self.indent.block, self.indent.alignment + delta),
                offset: self.indent.alignment + delta,
            }
        }
    }
    pub fn block(self) -> Shape {
        Shape {
            indent: self.indent.block_only(),
            ..self
        }
    }
    pub fn add_offset(self, delta: usize) -> Shape {
        Shape {
            offset: self.offset + delta,
            ..self
        }
    }
    pub fn sub_width(self, delta: usize) -> Option<Shape> {
        self.width
            .checked_sub(delta)
            .map(|width| Shape { width, ..self })
    }
    pub fn offset_left(self, delta: usize) -> Option<Shape> {
        self.add_offset(delta).sub_width(delta)
    }
    pub fn used_width(self) -> usize {
        self.indent.block + self.offset
    }
    pub fn rhs_overhead(self) -> usize {
        MAX_WIDTH.saturating_sub(self.used_width() + self.width)
    }
    pub fn infinite_width(self) -> Shape {
        Shape {
            width: 8096,
            ..self
        }
    }
}
