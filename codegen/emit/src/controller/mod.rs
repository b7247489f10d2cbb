//! The standalone controller: what a robot runs, without the simulator.
//!
//! One module per spec holding the parameters and gains, the model blocks the controller needs
//! (the sampled-data update, the PID law, the metric for anti-windup, `A(q)` and `V(q)` for
//! monitoring, the actuator map when the spec has inputs) and a `Controller` type whose `update`
//! is called once per sample. Its only dependency is `nalgebra` without default features and with
//! its `libm` feature: `#![no_std]`, no heap, no panics (every failure is a `ControlError`).
//!
//! The blocks are the same methods the simulation module has, printed by the same block emitter
//! for the controller's [`Target`]: its error type and, optionally, `f32`. The module's sections
//! are one file each: [`module`] (the types and the module around them), [`update`] (one
//! sample), [`settings`] (limits, integral state, parameters) and [`support`] (the functions
//! the methods call).

mod limits;

pub(crate) use limits::params_limits_read;
mod module;
mod settings;
mod support;
mod update;

use crate::block::{BlockCode, emit_block};
use crate::layout::SystemNames;
use crate::target::Target;
use module::ControllerModule;
use nhpid_model::{BlockKind, Model, ModelError, ModelOptions};
use nhpid_spec::Diagnostic;
use proc_macro2::TokenStream;
use quote::quote;

/// The floating-point type of a standalone controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Float {
    /// Double precision (the default, and the simulator's).
    #[default]
    F64,
    /// Single precision, for microcontrollers with a single-precision FPU.
    F32,
}

impl Float {
    /// The Rust type name.
    pub fn name(self) -> &'static str {
        match self {
            Float::F64 => "f64",
            Float::F32 => "f32",
        }
    }
}

impl std::str::FromStr for Float {
    type Err = String;
    fn from_str(s: &str) -> Result<Float, String> {
        match s {
            "f64" => Ok(Float::F64),
            "f32" => Ok(Float::F32),
            other => Err(format!(
                "unknown float type `{other}` (expected f64 or f32)"
            )),
        }
    }
}

/// Options of [`generate_controller`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerOptions {
    /// The scalar type of the controller's arithmetic (`f64`, or `f32` for small targets).
    pub float: Float,
    /// How the model behind the control law is built (route, parameters).
    pub model: ModelOptions,
}

/// The nalgebra requirement the `@generated` header states (the workspace's nalgebra version).
pub const NALGEBRA_REQUIREMENT: &str =
    r#"nalgebra = { version = "0.35", default-features = false, features = ["libm"] }"#;

/// The committed standalone controllers: spec and file, relative to the workspace root (the
/// `regenerate` example writes them; a test checks they are current).
pub const SHIPPED_CONTROLLERS: &[(&str, &str)] = &[
    (
        "specs/unicycle.nhpid",
        "examples/generated/unicycle_controller.rs",
    ),
    (
        "specs/diffdrive.nhpid",
        "examples/generated/diffdrive_controller.rs",
    ),
    (
        "specs/diffdrive_wheels.nhpid",
        "examples/generated/diffdrive_wheels_controller.rs",
    ),
];

/// The blocks a controller carries, in file order.
const CONTROLLER_BLOCKS: [BlockKind; 7] = [
    BlockKind::Metric,
    BlockKind::Constraints,
    BlockKind::ProjectionFactor,
    BlockKind::Pid,
    BlockKind::Actuation,
    BlockKind::Morse,
    BlockKind::ControllerStep,
];

/// Generates the standalone controller of the spec `src` (labelled `spec_label` in the header).
///
/// ```
/// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
/// let opts = nhpid_emit::ControllerOptions::default();
/// let g = nhpid_emit::generate_controller(&src, "specs/unicycle.nhpid", &opts).unwrap();
/// assert!(g.code.contains("pub struct UnicycleController {"));
/// assert!(!g.code.contains("std::"), "no std paths");
/// ```
pub fn generate_controller(
    src: &str,
    spec_label: &str,
    options: &ControllerOptions,
) -> Result<crate::Generated, Vec<Diagnostic>> {
    let checked = nhpid_spec::load(src)?;
    let model = Model::new(&checked.system, &options.model)?;
    let mut warnings = checked.warnings;
    warnings.extend(model.warnings().iter().cloned());
    let (code, stats) = generate_controller_model(&model, spec_label, options.float)?;
    Ok(crate::Generated {
        code,
        warnings,
        stats,
    })
}

/// [`generate_controller`] from an already built model.
pub fn generate_controller_model(
    model: &Model,
    spec_label: &str,
    float: Float,
) -> Result<(String, crate::Stats), Vec<Diagnostic>> {
    controller_source(model, spec_label, float, TokenStream::new())
}

/// The controller with its C ABI (`extern "C"` functions, symbols `prefix_*`; `prefix` defaults
/// to the system name in lower case) and the C header declaring them.
pub fn generate_controller_c_api(
    model: &Model,
    spec_label: &str,
    float: Float,
    prefix: Option<&str>,
) -> Result<(String, String, crate::Stats), Vec<Diagnostic>> {
    let api = crate::c_api::CApi::new(model, float, prefix);
    let (code, stats) = controller_source(model, spec_label, float, api.rust_tokens())?;
    // The `@generated` line names the command that regenerates the file: add the flag.
    let (first, rest) = code.split_once('\n').unwrap_or((&code, ""));
    let first = first.replacen("`.", " --c-api`.", 1);
    Ok((format!("{first}\n{rest}"), api.header(spec_label), stats))
}

/// The controller's file, `extra` items after its module.
fn controller_source(
    model: &Model,
    spec_label: &str,
    float: Float,
    extra: TokenStream,
) -> Result<(String, crate::Stats), Vec<Diagnostic>> {
    let names = SystemNames::new(model);
    let target = Target::controller(float);
    let blocks = controller_blocks(model, &names, target)?;
    let mut tokens = module_tokens(model, &names, spec_label, &blocks, target);
    tokens.extend(extra);
    let methods: Vec<&str> = blocks.iter().map(|(_, c)| c.text.as_str()).collect();
    let command = if target.single_precision() {
        "nhpid generate --controller --float f32"
    } else {
        "nhpid generate --controller"
    };
    let skeleton = crate::print::to_source_for(tokens, &methods, spec_label, command);
    let code = with_requirements(&skeleton);
    let stats = crate::Stats::new(model, &code, &blocks);
    Ok((code, stats))
}

/// The methods of the blocks the controller carries, built for `target`.
fn controller_blocks(
    model: &Model,
    names: &SystemNames,
    target: Target,
) -> Result<Vec<(BlockKind, BlockCode)>, Vec<Diagnostic>> {
    let symbolic = |e: nhpid_sym::SymError| {
        vec![
            ModelError::Symbolic {
                what: "the generated controller".into(),
                message: e.to_string(),
                span: model.system().name_span,
            }
            .to_diagnostic(),
        ]
    };
    CONTROLLER_BLOCKS
        .iter()
        .filter_map(|&kind| model.block(kind))
        .map(|block| {
            emit_block(model, names, block, target)
                .map(|code| (block.kind, code))
                .map_err(symbolic)
        })
        .collect()
}

/// The header's second paragraph: what the file needs.
fn with_requirements(code: &str) -> String {
    let (first, rest) = code.split_once('\n').unwrap_or((code, ""));
    format!(
        "{first}\n//\n// A standalone controller: `#![no_std]`, no heap, no panics. Its one dependency:\n//     {NALGEBRA_REQUIREMENT}\n{rest}"
    )
}

/// The controller's module, section by section: the error type, the output, the controller
/// with its state, its inherent impl (constants, `update`, settings, the block methods), the
/// functions those call.
fn module_tokens(
    model: &Model,
    names: &SystemNames,
    spec_label: &str,
    blocks: &[(BlockKind, BlockCode)],
    target: Target,
) -> TokenStream {
    let c = ControllerModule::new(model, names, spec_label, blocks, target);
    let sections = [
        c.error_type(),
        c.output_type(),
        c.state_type(),
        c.inherent_impl(),
        c.support_functions(),
    ];
    c.module(quote!(#(#sections)*))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::tests::model;

    fn tokens(m: &Model, blocks: &[(BlockKind, BlockCode)]) -> String {
        let names = SystemNames::new(m);
        let target = Target::controller(Float::F64);
        module_tokens(m, &names, "s.nhpid", blocks, target).to_string()
    }

    /// The single-precision controller is the double-precision one with the scalar type and its
    /// typed literals in `f32` (what a word-by-word rewrite of the text gives) and its own pivot
    /// tolerance, up to layout:
    /// every emitting function takes the scalar type from the target, none writes `f64` itself.
    #[test]
    fn the_f32_controller_is_the_f64_one_in_single_precision() {
        fn single(text: &str) -> String {
            let mut out = String::new();
            let mut word = String::new();
            for c in text.chars().chain(std::iter::once(' ')) {
                let decimal = c == '.'
                    && word.starts_with(|d: char| d.is_ascii_digit())
                    && word.chars().all(|d| d.is_ascii_digit());
                if c.is_ascii_alphanumeric() || c == '_' || decimal {
                    word.push(c);
                    continue;
                }
                let number = word.starts_with(|d: char| d.is_ascii_digit());
                if word == "f64" || (number && word.ends_with("f64")) {
                    word.truncate(word.len() - 3);
                    word.push_str("f32");
                }
                out.push_str(&word);
                word.clear();
                out.push(c);
            }
            out.pop();
            out
        }
        for spec in ["unicycle", "ntrailer/ntrailer_3", "tracking/sphere_line"] {
            let src = std::fs::read_to_string(crate::block::tests::spec_path(spec)).unwrap();
            let generated = |float| {
                let opts = ControllerOptions {
                    float,
                    ..Default::default()
                };
                generate_controller(&src, "s.nhpid", &opts).unwrap().code
            };
            let (double, f32_code) = (generated(Float::F64), generated(Float::F32));
            let body = |c: &str| c.split_once('\n').unwrap().1.to_string();
            assert!(!f32_code.contains("f64"), "{spec}");
            // The pivot tolerance is the one value that is not the same number in both.
            let retyped = single(&body(&double)).replace(
                "PIVOT_TOLERANCE: f32 = 1e-13;",
                "PIVOT_TOLERANCE: f32 = 5e-5;",
            );
            assert!(crate::same_code(&retyped, &body(&f32_code)), "{spec}");
        }
    }

    #[test]
    fn the_stumpff_helper_is_carried_only_where_a_block_calls_it() {
        let m = model("unicycle");
        let names = SystemNames::new(&m);
        let mut blocks: Vec<(BlockKind, BlockCode)> = CONTROLLER_BLOCKS
            .iter()
            .filter_map(|&k| m.block(k))
            .map(|b| {
                let target = Target::controller(Float::F64);
                (b.kind, emit_block(&m, &names, b, target).unwrap())
            })
            .collect();
        assert!(!tokens(&m, &blocks).contains("stumpff"));
        blocks[0].1.text.push_str("let c2 = stumpff(2, s);");
        let with = tokens(&m, &blocks);
        assert!(
            with.contains("fn stumpff (k : u32 , s : f64) -> f64"),
            "{with}"
        );
        assert_eq!(with.matches("fn stumpff").count(), 1);
    }
}
