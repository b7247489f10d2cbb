//! Retyping printed code for another target: the floating-point type (`f64` → `f32`) and the
//! error type the block methods name (`SystemError` → `ControlError`).
//!
//! The block printer writes `f64` and `SystemError`; the standalone controller wants its own
//! error type and, for microcontrollers with a single-precision FPU, `f32`. Rewriting the printed
//! text keeps one printer for every target. The rewrite works on whole identifier-like words, so a
//! temporary named `t_3f64ab` is never touched, while a typed literal `2.0f64` becomes `2.0f32`.

/// What to rewrite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Retype {
    /// Replace the word `f64` (and the `f64` suffix of float literals) by `f32`.
    pub single_precision: bool,
    /// Replace the word `SystemError` by `ControlError`.
    pub control_error: bool,
}

impl Retype {
    /// Rewrites `text`; the identity when nothing is asked.
    pub fn apply(self, text: &str) -> String {
        if !self.single_precision && !self.control_error {
            return text.to_string();
        }
        let mut out = String::with_capacity(text.len());
        let mut word = String::new();
        for c in text.chars() {
            // A `.` belongs to a number only after its integer digits (`2.0f64`, not the `.` of
            // `2.0f64.sin()`).
            let decimal_point = c == '.' && word_is_integer(&word);
            if c.is_ascii_alphanumeric() || c == '_' || decimal_point {
                word.push(c);
            } else {
                self.flush(&mut word, &mut out);
                out.push(c);
            }
        }
        self.flush(&mut word, &mut out);
        out
    }

    fn flush(self, word: &mut String, out: &mut String) {
        if self.single_precision && word == "f64" {
            out.push_str("f32");
        } else if self.single_precision && word_is_number(word) && word.ends_with("f64") {
            out.push_str(&word[..word.len() - 3]);
            out.push_str("f32");
        } else if self.control_error && word == "SystemError" {
            out.push_str("ControlError");
        } else {
            out.push_str(word);
        }
        word.clear();
    }
}

/// A word that began as a number literal (so its suffix belongs to it).
fn word_is_number(word: &str) -> bool {
    word.starts_with(|c: char| c.is_ascii_digit())
}

/// The integer digits of a number literal so far.
fn word_is_integer(word: &str) -> bool {
    word_is_number(word) && word.chars().all(|c| c.is_ascii_digit() || c == '_')
}

#[cfg(test)]
mod tests {
    use super::Retype;

    const BOTH: Retype = Retype {
        single_precision: true,
        control_error: true,
    };

    #[test]
    fn types_and_typed_literals_change() {
        let src = "fn f(x: &[f64; 3]) -> Result<SVector<f64, 3>, SystemError> { 2.0f64.sin() + 1.5e-3f64 }";
        assert_eq!(
            BOTH.apply(src),
            "fn f(x: &[f32; 3]) -> Result<SVector<f32, 3>, ControlError> { 2.0f32.sin() + 1.5e-3f32 }"
        );
    }

    #[test]
    fn identifiers_that_merely_contain_the_words_stay() {
        let src = "let t_3f64ab = x_f64 + f64_max + SystemErrors + a.f64;";
        let out = BOTH.apply(src);
        assert!(out.contains("t_3f64ab") && out.contains("x_f64") && out.contains("f64_max"));
        assert!(out.contains("SystemErrors"));
        // A field access `.f64` is a word of its own after the dot.
        assert!(out.ends_with("a.f32;"));
    }

    #[test]
    fn untyped_literals_and_method_calls_on_numbers_keep_their_shape() {
        assert_eq!(
            BOTH.apply("0.5 * x + 10.0f64.ln()"),
            "0.5 * x + 10.0f32.ln()"
        );
        let none = Retype {
            single_precision: false,
            control_error: false,
        };
        assert_eq!(none.apply("f64 SystemError"), "f64 SystemError");
    }
}
