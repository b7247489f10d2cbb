//! One model block as one inherent method: a single [`Program`] over all its compute steps and
//! outputs (so common subexpressions are shared across steps), with the factorisations and solves
//! interleaved where their inputs are ready.
//!
//! Emission runs in five phases, one module each, every phase reading only what the earlier
//! ones produced:
//!
//! 1. [`collect`]: where each input of the block's program comes from;
//! 2. [`naming`]: the local name of every bound value;
//! 3. steps and 4. outputs ([`body`]): the statements, plan step by plan step, then the
//!    returned values;
//! 5. [`signature`]: parameters, return type and doc comment.
//!
//! The program itself is the model's ([`Model::program`]): the one the route choice costed, so
//! common-subexpression elimination runs once per block.

mod body;
mod collect;
mod naming;
mod signature;

use crate::expr::Printer;
use crate::layout::SystemNames;
use crate::target::Target;
use nhpid_model::{Block, InputGroup, Model, SolveCost};
#[cfg(test)]
use nhpid_sym::Program;
use nhpid_sym::{FlopCount, SymError};
use proc_macro2::TokenStream;
use quote::quote;

/// A comment line inside a function body: printed as a statement, turned into `// text` after
/// pretty-printing (syn has no tokens for comments).
pub fn comment(text: &str) -> TokenStream {
    quote!(__nhpid_comment!(#text);)
}

/// An empty line inside a function body (see [`comment`]).
pub fn blank() -> TokenStream {
    quote!(__nhpid_blank!();)
}

/// The emitted method of one block, pretty-printed at its place in the file (a method of the
/// system's `impl` inside its module), with what the rest of the file needs to know about it.
pub struct BlockCode {
    pub text: String,
    /// Whether the method returns `Result` (it has a numeric solve).
    pub fallible: bool,
    pub flops: FlopCount,
    pub solve: SolveCost,
}

/// Parameter names of the generated methods (and helper functions), reserved for the inputs'
/// locals of every method.
pub const RESERVED: &[&str] = &[
    "q", "v", "z", "gamma", "c", "h", "u", "lu", "solve", "finite", "fixed", "rows", "SMatrix",
    "SVector", "stumpff",
];

/// The names one method body cannot bind: the functions and types every method may call, and
/// its own parameters. Another method's parameter name is free, so `controller_step` returns
/// its `gamma` as `gamma`, not `gamma_2`.
pub fn reserved_in(block: &Block) -> Vec<&'static str> {
    let mut names = vec![
        "lu", "solve", "finite", "fixed", "rows", "SMatrix", "SVector", "stumpff",
    ];
    names.extend(block.inputs.iter().filter_map(|&g| param_name(g)));
    names
}

/// Doc attributes, one per line.
pub fn doc_lines(lines: &[String]) -> TokenStream {
    let attrs = lines.iter().map(|l| {
        let l = if l.is_empty() {
            String::new()
        } else {
            format!(" {l}")
        };
        quote!(#[doc = #l])
    });
    quote!(#(#attrs)*)
}

/// A one-line description of a flop count.
pub fn flops_text(f: &FlopCount, solve: &SolveCost) -> String {
    let mut parts = Vec::new();
    for (n, what) in [
        (f.add, "add"),
        (f.mul, "mul"),
        (f.div, "div"),
        (f.sqrt, "sqrt"),
        (f.trig, "trig"),
        (f.exp_ln, "exp/ln"),
        (f.pow, "pow"),
    ] {
        if n > 0 {
            parts.push(format!("{n} {what}"));
        }
    }
    let mut s = if parts.is_empty() {
        "no arithmetic".to_string()
    } else {
        format!("{} ({})", parts.join(", "), f.total())
    };
    if solve.factors + solve.solves + solve.products > 0 {
        let mut numeric = Vec::new();
        if solve.factors + solve.solves > 0 {
            numeric.push(format!(
                "{} LU factorisation(s) and {} solve(s)",
                solve.factors, solve.solves
            ));
        }
        if solve.products > 0 {
            numeric.push(format!("{} matrix–vector product(s)", solve.products));
        }
        s.push_str(&format!(
            "; {}, {} flops",
            numeric.join(", "),
            solve.total()
        ));
    }
    s
}

/// Emit `model`'s block `block` as a method; `names` gives the system's identifiers. The
/// program printed is the model's ([`Model::program`]: built once, shared with the route choice
/// and with the cost quoted in callers' docs).
pub fn emit_block(
    model: &Model,
    names: &SystemNames,
    block: &Block,
    target: Target,
) -> Result<BlockCode, SymError> {
    let prog = model
        .program(block.kind)
        .expect("emit_block is given the model's own blocks")?;
    debug_assert!(
        model
            .block(block.kind)
            .is_some_and(|b| std::ptr::eq(b, block))
    );
    let collected = collect::Collected::new(model, block, prog);
    let mut naming = naming::Naming::new(model, names, block, &collected);
    let printer = Printer::new(
        model.ctx(),
        prog,
        naming.refs.clone(),
        &mut naming.scope,
        target,
    );
    let mut body = body::Body::new(model, block, printer, &naming);
    body.steps(&naming);
    let returned = body.outputs(&mut naming);
    let fallible = body.fallible;
    let flops = prog.flops();
    let solve = block.solve_cost();
    let docs = signature::doc(model, block, &flops, &solve, fallible, target);
    let params = signature::parameters(model, block, &naming, target);
    let tokens = signature::method(
        block,
        docs,
        &params,
        returned.ty,
        fallible,
        &body.statements,
        target,
    );
    Ok(BlockCode {
        text: crate::print::method_text(tokens, body.printer.take_spliced()),
        fallible,
        flops,
        solve,
    })
}

/// The parameter name of an input group in generated signatures (`None`: read from `self`).
fn param_name(g: InputGroup) -> Option<&'static str> {
    match g {
        InputGroup::Config => Some("q"),
        InputGroup::Velocity => Some("v"),
        InputGroup::Integral => Some("z"),
        InputGroup::Covector => Some("gamma"),
        InputGroup::Lyapunov => Some("c"),
        InputGroup::SamplePeriod => Some("h"),
        InputGroup::Time => Some("t"),
        InputGroup::Actuators => Some("u"),
        InputGroup::Params | InputGroup::Gains | InputGroup::Disturbance => None,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nhpid_model::BlockKind;

    /// The path of a shipped spec by name (`unicycle`, `ntrailer/ntrailer_1`).
    pub fn spec_path(name: &str) -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../specs")
            .join(format!("{name}.nhpid"))
    }

    /// The model of a shipped spec, with its default options.
    pub fn model(name: &str) -> Model {
        let src = std::fs::read_to_string(spec_path(name)).unwrap();
        let sys = nhpid_spec::load(&src).unwrap().system;
        Model::new(&sys, &Default::default()).unwrap()
    }

    #[test]
    fn the_emitter_prints_the_model_program() {
        // One CSE per block: the program the emitter prints is the cached one, and the cached
        // right-hand side (seeded by the route choice) is what a fresh build gives.
        let m = model("ntrailer/ntrailer_1");
        let rhs = m.block(BlockKind::Rhs).unwrap();
        let cached = m.program(BlockKind::Rhs).unwrap().unwrap();
        let mut outs = Vec::new();
        for s in &rhs.plan.steps {
            if let nhpid_model::Step::Compute { exprs, .. } = s {
                outs.extend_from_slice(exprs);
            }
        }
        outs.extend(rhs.output_exprs());
        let fresh = Program::new(m.ctx(), &cached.inputs, &outs).unwrap();
        assert_eq!(*cached, fresh);
        // Asked again, the model hands out the same program (not a second build).
        assert!(std::ptr::eq(
            cached,
            m.program(BlockKind::Rhs).unwrap().unwrap()
        ));
    }

    #[test]
    fn describes_flop_counts() {
        let f = FlopCount {
            add: 2,
            mul: 3,
            ..Default::default()
        };
        assert_eq!(flops_text(&f, &SolveCost::default()), "2 add, 3 mul (5)");
        assert_eq!(
            flops_text(&FlopCount::default(), &SolveCost::default()),
            "no arithmetic"
        );
    }
}
