//! Reading a spec file and building its model, with diagnostics rendered for a terminal.

use nhpid_model::{Model, ModelOptions};
use nhpid_spec::{Diagnostic, render};
use std::path::Path;

/// A loaded spec: its text, the label used in diagnostics, and its model.
pub struct Loaded {
    /// The name diagnostics give the spec (its path, or `<stdin>`).
    pub label: String,
    /// The spec's text.
    pub source: String,
    /// The spec's model, built with the options asked for.
    pub model: Model,
    /// Rendered warnings (spec and geometry), empty when there are none.
    pub warnings: String,
}

/// Why a spec could not be loaded: an unreadable file, or rendered diagnostics.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The spec has errors: the rendered diagnostics (file:line:col, carets) and where the
    /// first one points.
    #[error("{rendered}")]
    Spec {
        /// Every diagnostic, rendered (file:line:col, carets).
        rendered: String,
        /// Where the first one points, for tools that locate it.
        first: Option<SpecLocation>,
    },
}

/// Where a diagnostic points: its code and the 1-based line and column (in characters) of its
/// primary span's start, as the rendered `--> file:LINE:COLUMN` shows them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecLocation {
    /// The diagnostic's code.
    pub code: &'static str,
    /// The line, from 1.
    pub line: usize,
    /// The column in characters, from 1.
    pub column: usize,
}

impl SpecLocation {
    /// The location of `d` in `source`.
    pub fn of(d: &Diagnostic, source: &str) -> SpecLocation {
        let mut start = d.primary.start.min(source.len());
        while !source.is_char_boundary(start) {
            start -= 1;
        }
        let before = &source[..start];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        SpecLocation {
            code: d.code,
            line: before.matches('\n').count() + 1,
            column: source[line_start..start].chars().count() + 1,
        }
    }
}

/// Parse, check and derive the model of a spec's text.
pub fn model_from_source(
    label: &str,
    source: &str,
    options: &ModelOptions,
) -> Result<Loaded, LoadError> {
    let fail = |d: Vec<Diagnostic>| LoadError::Spec {
        rendered: render(&d, label, source),
        first: d.first().map(|d| SpecLocation::of(d, source)),
    };
    let checked = nhpid_spec::load(source).map_err(fail)?;
    let model = Model::new(&checked.system, options).map_err(fail)?;
    let mut warnings: Vec<Diagnostic> = checked.warnings;
    warnings.extend(model.warnings().iter().cloned());
    let warnings = if warnings.is_empty() {
        String::new()
    } else {
        render(&warnings, label, source)
    };
    Ok(Loaded {
        label: label.to_string(),
        source: source.to_string(),
        model,
        warnings,
    })
}

/// [`model_from_source`] on a file, with default options.
pub fn model_from_path(path: impl AsRef<Path>) -> Result<Loaded, LoadError> {
    model_from_path_with(path, &ModelOptions::default())
}

/// [`model_from_source`] on a file.
pub fn model_from_path_with(
    path: impl AsRef<Path>,
    options: &ModelOptions,
) -> Result<Loaded, LoadError> {
    let path = path.as_ref();
    let label = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        path: label.clone(),
        source,
    })?;
    model_from_source(&label, &source, options)
}
