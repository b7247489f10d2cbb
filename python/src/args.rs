//! Keyword arguments as the command line's arguments: `t_end=30` is `--t-end=30`, a dict
//! `box={"x": (-1, 1)}` is `--box x=-1:1` (one per entry), a sequence `lyapunov=(1, 2, 3, 4)`
//! is `--lyapunov 1,2,3,4`, `search=True` is `--search`. The command line's parser then checks
//! and converts them, so the keywords have the flags' names, defaults, checks and messages.

use clap::{ArgAction, CommandFactory, FromArgMatches};
use nhpid::cli::{Cli, Command};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyString};
use std::collections::HashMap;
use std::sync::{Mutex, MutexGuard, OnceLock};

/// Flags no method takes as a keyword: `--set` and `--route` belong to `load` (the System is
/// built with them), output files are the caller's business in Python (`to_json()`), and
/// `sweep`'s plot and merge options act on files, and `generate`'s C ABI (`--c-api`, its
/// `--header` and `--c-prefix`) writes a header next to an output file.
const NOT_KEYWORDS: &[&str] = &[
    "set", "route", "json", "csv", "plot", "svg", "axes", "merge", "output", "check", "c-api",
    "header", "c-prefix",
];

/// The keyword of a long flag: `--t-end` is `t_end`; `--input` (repeated, one per input) is
/// `inputs`.
fn keyword_of(long: &str) -> String {
    if long == "input" {
        "inputs".to_string()
    } else {
        long.replace('-', "_")
    }
}

/// The command line's parser, built once: building it (every command, every flag) costs more
/// than a parse.
fn parser() -> MutexGuard<'static, clap::Command> {
    static PARSER: OnceLock<Mutex<clap::Command>> = OnceLock::new();
    PARSER
        .get_or_init(|| {
            let mut cli = Cli::command();
            cli.build();
            Mutex::new(cli)
        })
        .lock()
        .unwrap_or_else(|p| p.into_inner())
}

/// The flags of `command` that are keywords: (keyword, argument), for every command once a
/// process.
fn keyword_args(command: &str) -> PyResult<&'static [(String, clap::Arg)]> {
    static TABLES: OnceLock<HashMap<String, Vec<(String, clap::Arg)>>> = OnceLock::new();
    let tables = TABLES.get_or_init(|| {
        // The commands as declared: the parser, once built, also lists the global and the
        // generated flags (`--help`) under every command.
        Cli::command()
            .get_subcommands()
            .map(|sub| {
                let keywords = sub
                    .get_arguments()
                    .filter_map(|a| {
                        let long = a.get_long()?;
                        (!NOT_KEYWORDS.contains(&long)).then(|| (keyword_of(long), a.clone()))
                    })
                    .collect();
                (sub.get_name().to_string(), keywords)
            })
            .collect()
    });
    tables
        .get(command)
        .map(Vec::as_slice)
        .ok_or_else(|| PyValueError::new_err(format!("no command `{command}`")))
}

/// The command line's arguments of `nhpid COMMAND SPEC` for the keyword arguments (the spec is
/// a placeholder: the caller has loaded it). An unknown keyword is a `TypeError`, as Python
/// reports one; `method` names the call in that message.
pub fn argv(
    command: &str,
    kwargs: Option<&Bound<'_, PyDict>>,
    method: &str,
) -> PyResult<Vec<String>> {
    let args = keyword_args(command)?;
    let mut out = vec![
        "nhpid".to_string(),
        command.to_string(),
        "<python>".to_string(),
    ];
    let Some(kwargs) = kwargs else {
        return Ok(out);
    };
    for (key, value) in kwargs.iter() {
        let key: String = key.extract()?;
        let Some((_, arg)) = args.iter().find(|(k, _)| *k == key) else {
            return Err(PyTypeError::new_err(format!(
                "{method} got an unexpected keyword argument '{key}'"
            )));
        };
        if value.is_none() {
            continue;
        }
        let flag = format!("--{}", arg.get_long().expect("keyword flags are long"));
        if matches!(arg.get_action(), ArgAction::SetTrue) {
            if !value.is_instance_of::<PyBool>() {
                return Err(PyTypeError::new_err(format!(
                    "{method}: {key} must be True or False"
                )));
            }
            if value.is_truthy()? {
                out.push(flag);
            }
        } else if let Ok(dict) = value.cast::<PyDict>() {
            for (name, v) in dict.iter() {
                let name: String = name.str()?.to_string();
                out.push(format!("{flag}={name}={}", entry(&v)?));
            }
        } else if value.is_instance_of::<PyString>() {
            out.push(format!("{flag}={}", scalar(&value)?));
        } else if let Ok(items) = value.try_iter() {
            let items: Vec<String> = items.map(|x| scalar(&x?)).collect::<PyResult<_>>()?;
            out.push(format!("{flag}={}", items.join(",")));
        } else {
            out.push(format!("{flag}={}", scalar(&value)?));
        }
    }
    Ok(out)
}

/// A dict entry's value: a pair `(lo, hi)` is the range `lo:hi`, anything else a scalar.
fn entry(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if !v.is_instance_of::<PyString>()
        && let Ok(items) = v.try_iter()
    {
        let items: Vec<String> = items.map(|x| scalar(&x?)).collect::<PyResult<_>>()?;
        if items.len() != 2 {
            return Err(PyValueError::new_err(format!(
                "a range is a pair (lo, hi), got {} values",
                items.len()
            )));
        }
        return Ok(items.join(":"));
    }
    scalar(v)
}

/// One value as the command line writes it: text as is, integers as integers, other numbers
/// in Rust's shortest round-trip form (`300.0` is `300`, so numpy integers count too; `NaN` and
/// `inf` reach the parser, which refuses them where the command does).
fn scalar(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return s.extract::<String>();
    }
    if v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "expected a number or a string, got {}",
            v.repr()?
        )));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.str()?.to_string());
    }
    let x: f64 = v.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "expected a number or a string, got {}",
            v.repr()
                .map_or_else(|_| "a value".to_string(), |r| r.to_string())
        ))
    })?;
    Ok(format!("{x}"))
}

/// Parse the arguments with the command line's parser; its errors are `ValueError`s with its
/// text (without the pointer to `--help`).
pub fn parse(argv: Vec<String>) -> PyResult<Command> {
    let mut parser = parser();
    let parsed = parser
        .try_get_matches_from_mut(argv)
        .and_then(|mut m| Cli::from_arg_matches_mut(&mut m).map_err(|e| e.format(&mut parser)));
    match parsed {
        Ok(cli) => Ok(cli.command),
        Err(e) => {
            let text = e.render().to_string();
            let text = text
                .lines()
                .filter(|l| !l.starts_with("For more information") && !l.starts_with("Usage:"))
                .collect::<Vec<_>>()
                .join("\n");
            Err(PyValueError::new_err(text.trim().to_string()))
        }
    }
}

/// The defaults of a command's keyword flags.
pub fn defaults(command: &str) -> PyResult<Vec<(String, Option<String>)>> {
    Ok(keyword_args(command)?
        .iter()
        .map(|(k, a)| {
            if matches!(a.get_action(), ArgAction::SetTrue) {
                return (k.clone(), Some("false".to_string()));
            }
            let d: Vec<String> = a
                .get_default_values()
                .iter()
                .map(|v| v.to_string_lossy().into_owned())
                .collect();
            (k.clone(), (!d.is_empty()).then(|| d.join(",")))
        })
        .collect())
}
