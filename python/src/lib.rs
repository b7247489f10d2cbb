//! `nhpid._nhpid`: the extension module of the `nhpid` Python package.
//!
//! A thin layer over the facade: [`system::System`] holds a loaded spec and its tape-backed
//! closed loop (`nhpid::interp::TapeSystem`); `simulate`, `certify`, `critical`, `sweep` and
//! `generate` turn their keyword arguments into the command line's arguments ([`args`]) and call
//! the same library functions the `nhpid` command runs, so defaults, checks, messages and JSON are
//! the command's own. Long computations release the GIL.

#![warn(missing_docs)]

mod args;
mod controller;
mod convert;
mod errors;
mod system;
mod trajectory;

use pyo3::prelude::*;

/// The Rust text `nhpid generate` prints for a spec (a path to a `.nhpid` file, or the spec
/// text itself).
///
/// Keyword arguments are the command's flags: ``controller=True`` writes the standalone
/// controller (``no_std``, no heap) instead of the simulation module, ``float="f32"`` its
/// floating-point type, ``fixed_params=True`` compiles the parameters in as constants.
///
/// Raises ``SpecError`` for a spec with errors, ``ValueError`` for a bad flag value.
#[pyfunction]
#[pyo3(signature = (spec, **kwargs), text_signature = "(spec, *, controller=False, float='f64', fixed_params=False)")]
fn generate(
    py: Python<'_>,
    spec: &str,
    kwargs: Option<&Bound<'_, pyo3::types::PyDict>>,
) -> PyResult<String> {
    let (label, source) = system::spec_text(spec)?;
    let argv = args::argv("generate", kwargs, "generate()")?;
    let nhpid::cli::Command::Generate(a) = args::parse(argv)? else {
        unreachable!("argv names the generate command")
    };
    let generated = py
        .detach(|| nhpid::cli::generate::generated(&a, &source, &label))
        .map_err(|d| errors::spec_error(py, &d, &label, &source))?;
    Ok(generated.code)
}

/// The command line's defaults of a command's flags, by keyword name (`None` for a flag without
/// one): what the keyword arguments of the matching method default to.
#[pyfunction]
fn _cli_defaults(command: &str) -> PyResult<Vec<(String, Option<String>)>> {
    args::defaults(command)
}

/// Geometric PID controllers for nonholonomic mechanical systems (Rust extension module).
#[pymodule]
fn _nhpid(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<errors::Error>())?;
    m.add("SpecError", py.get_type::<errors::SpecError>())?;
    m.add("ControlError", py.get_type::<errors::ControlError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add_class::<system::System>()?;
    m.add_class::<trajectory::Trajectory>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(system::load, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(_cli_defaults, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
