//! The package's exceptions, and the facade's errors mapped onto them.

use nhpid::cli::CliError;
use nhpid::cli::simulate::RunError;
use nhpid::load::{LoadError, SpecLocation};
use pyo3::exceptions::{PyException, PyOSError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    nhpid,
    Error,
    PyException,
    "Base class of the errors nhpid raises (besides ValueError for bad arguments)."
);
pyo3::create_exception!(
    nhpid,
    SpecError,
    Error,
    "A spec with errors. The message is the diagnostic the command line prints \
     (rustc-style, file:line:column and carets); `.line`, `.column` (1-based) and `.code` \
     (e.g. 'E0003') locate the first error."
);
pyo3::create_exception!(
    nhpid,
    ControlError,
    Error,
    "The controller produced no output: an input that is not finite, a sample period that \
     is not positive, a singular matrix or a result that is not finite. The integral state \
     is left unchanged."
);
pyo3::create_exception!(
    nhpid,
    SimulationError,
    Error,
    "A run or an evaluation of the closed loop failed (a result that is not finite, a \
     singular matrix, a run that left the constraint distribution)."
);

/// A `SpecError` with its location attributes (`None` when there is no diagnostic).
fn spec_error_at(py: Python<'_>, rendered: &str, first: Option<&SpecLocation>) -> PyErr {
    let err = SpecError::new_err(rendered.trim_end().to_string());
    let value = err.value(py);
    let (line, column, code) = match first {
        Some(l) => (Some(l.line), Some(l.column), Some(l.code)),
        None => (None, None, None),
    };
    // Setting attributes on a fresh exception object cannot fail.
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    let _ = value.setattr("code", code);
    err
}

/// `SpecError` from rendered diagnostics of `source`.
pub fn spec_error(
    py: Python<'_>,
    diags: &[nhpid_spec::Diagnostic],
    label: &str,
    source: &str,
) -> PyErr {
    let rendered = nhpid_spec::render(diags, label, source);
    let first = diags.first().map(|d| SpecLocation::of(d, source));
    spec_error_at(py, &rendered, first.as_ref())
}

/// A load failure: `OSError` for an unreadable file, `SpecError` for a spec with errors.
pub fn load_error(py: Python<'_>, e: LoadError) -> PyErr {
    match e {
        LoadError::Io { .. } => PyOSError::new_err(e.to_string()),
        LoadError::Spec { rendered, first } => spec_error_at(py, &rendered, first.as_ref()),
    }
}

/// A command's usage or analysis error: `ValueError` with the command line's message.
pub fn usage(e: CliError) -> PyErr {
    PyValueError::new_err(e.message.trim_end().to_string())
}

/// A run that did not happen, by the kind of its error: `ValueError` for arguments that do
/// not describe a run of the system, `SimulationError` for a run that failed; both with the
/// command line's message.
pub fn run_error(e: RunError) -> PyErr {
    match e {
        RunError::Usage(e) => usage(e),
        RunError::Failed(e) => simulation(e),
    }
}

/// A run that failed (or left the constraint distribution): `SimulationError` with the command
/// line's message.
pub fn simulation(e: CliError) -> PyErr {
    SimulationError::new_err(e.message.trim_end().to_string())
}

/// An evaluation of the closed loop that failed.
pub fn evaluation(e: nhpid_runtime::SystemError) -> PyErr {
    SimulationError::new_err(e.to_string())
}
