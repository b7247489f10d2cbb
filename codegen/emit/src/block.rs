//! One model block as one inherent method: a single [`Program`] over all its compute steps and
//! outputs (so common subexpressions are shared across steps), with the factorisations and solves
//! interleaved where their inputs are ready.

use crate::expr::{InputRef, Printer, ident};
use crate::layout::SystemNames;
use crate::names::{Scope, snake_case};
use nhpid_model::{Block, InputGroup, Model, SolveCost, Step};
use nhpid_sym::HashMap;
use nhpid_sym::{FlopCount, Id, Operand, Program, SymError};
use proc_macro2::{Literal, TokenStream};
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

/// Parameter names of the generated methods (and helper functions), reserved in every body.
pub const RESERVED: &[&str] = &[
    "q", "v", "z", "gamma", "c", "h", "u", "lu", "solve", "finite", "fixed", "rows", "SMatrix",
    "SVector",
];

/// Whether an output is printed as an `f64` (the model says so: a 1×1 output is otherwise a
/// vector or matrix of a one-dimensional system).
pub fn is_scalar(o: &nhpid_model::Output) -> bool {
    o.scalar
}

fn shape_ty(scalar: bool, rows: usize, cols: usize) -> TokenStream {
    let (r, c) = (
        Literal::usize_unsuffixed(rows),
        Literal::usize_unsuffixed(cols),
    );
    match (rows, cols) {
        _ if scalar => quote!(f64),
        (_, 1) => quote!(SVector<f64, #r>),
        _ => quote!(SMatrix<f64, #r, #c>),
    }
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

/// Emit one block. `names` gives the system's identifiers.
pub fn emit_block(
    model: &Model,
    names: &SystemNames,
    block: &Block,
) -> Result<BlockCode, SymError> {
    let ctx = &model.ctx;
    let n = model.dim();
    // Program inputs: the block's input groups, then auxiliaries in creation order.
    let mut symbols: Vec<Id> = Vec::new();
    let mut group_of: Vec<(InputGroup, usize)> = Vec::new();
    for &g in &block.inputs {
        for (i, &s) in model.input_symbols(g).iter().enumerate() {
            symbols.push(s);
            group_of.push((g, i));
        }
    }
    let group_inputs = symbols.len();
    let mut outs: Vec<Id> = Vec::new();
    // aux symbol index → what it is
    enum Aux {
        Computed {
            output: usize,
            label: String,
            i: usize,
        },
        Solved {
            step: usize,
            i: usize,
        },
        /// Entry `i` of output `output` of the block a `Step::Call` calls.
        Called {
            step: usize,
            output: usize,
            i: usize,
        },
    }
    let mut aux: Vec<Aux> = Vec::new();
    for (si, s) in block.plan.steps.iter().enumerate() {
        match s {
            Step::Compute {
                label,
                targets,
                exprs,
            } => {
                for (i, (&t, &e)) in targets.iter().zip(exprs).enumerate() {
                    symbols.push(t);
                    aux.push(Aux::Computed {
                        output: outs.len(),
                        label: label.clone(),
                        i,
                    });
                    outs.push(e);
                }
            }
            Step::Solve { results, .. } | Step::Apply { results, .. } => {
                for (i, &r) in results.iter().enumerate() {
                    symbols.push(r);
                    aux.push(Aux::Solved { step: si, i });
                }
            }
            Step::Call {
                block: kind,
                results,
            } => {
                let callee = callee_of(model, *kind);
                let mut at = 0;
                for (output, o) in callee.outputs.iter().enumerate() {
                    for i in 0..o.exprs.len() {
                        symbols.push(results[at]);
                        aux.push(Aux::Called {
                            step: si,
                            output,
                            i,
                        });
                        at += 1;
                    }
                }
            }
            Step::Factor { .. } | Step::Matrix { .. } => {}
        }
    }
    let first_output = outs.len();
    outs.extend(block.output_exprs());
    let prog = Program::new(ctx, &symbols, &outs)?;
    let slot: HashMap<Id, usize> = symbols.iter().enumerate().map(|(i, &s)| (s, i)).collect();

    // How often the program reads each input.
    let mut input_uses = vec![0u32; symbols.len()];
    for t in &prog.temps {
        for o in t.op.operands() {
            if let Operand::Input(k) = o {
                input_uses[k] += 1;
            }
        }
    }
    for o in &prog.outputs {
        if let Operand::Input(k) = o {
            input_uses[*k] += 1;
        }
    }

    let mut scope = Scope::new(RESERVED);
    let mut inputs: Vec<InputRef> = Vec::with_capacity(symbols.len());
    let mut bindings: Vec<TokenStream> = Vec::new();
    let mut group_used: HashMap<InputGroup, bool> = HashMap::default();
    for (k, &(g, i)) in group_of.iter().enumerate() {
        let used = input_uses[k] > 0;
        *group_used.entry(g).or_default() |= used;
        let (want, source) = input_source(names, g, i);
        if used {
            let name = scope.claim(&want);
            let id = ident(&name);
            bindings.push(quote!(let #id = #source;));
            inputs.push(InputRef::Local(name));
        } else {
            inputs.push(InputRef::Local(want));
        }
    }
    // Names of factorisations and solve results, in step order.
    let mut step_names: HashMap<usize, String> = HashMap::default();
    for (si, s) in block.plan.steps.iter().enumerate() {
        match s {
            Step::Factor { label, .. } | Step::Matrix { label, .. } => {
                step_names.insert(si, scope.claim(&snake_case(label)));
            }
            Step::Solve { results, .. } | Step::Apply { results, .. } => {
                let label = aux_label(ctx, results[0]);
                step_names.insert(si, scope.claim(&snake_case(&label)));
            }
            Step::Compute { .. } | Step::Call { .. } => {}
        }
    }
    // Names of called blocks' outputs (`_` when this block reads none of an output).
    let mut call_names: HashMap<(usize, usize), String> = HashMap::default();
    for (j, a) in aux.iter().enumerate() {
        if let Aux::Called { step, output, .. } = a {
            let used = input_uses[group_inputs + j] > 0;
            let entry = call_names
                .entry((*step, *output))
                .or_insert_with(|| "_".into());
            if used && entry == "_" {
                let Step::Call { block: kind, .. } = &block.plan.steps[*step] else {
                    unreachable!()
                };
                let o = &callee_of(model, *kind).outputs[*output];
                *entry = scope.claim(&snake_case(&o.name));
            }
        }
    }
    for (j, a) in aux.iter().enumerate() {
        let k = group_inputs + j;
        inputs.push(match a {
            Aux::Computed { output, label, i } => {
                // A computed auxiliary read by the program itself gets its own `let`.
                if input_uses[k] > 0 {
                    InputRef::ComputedLocal(scope.claim(&format!("{}_{i}", snake_case(label))))
                } else {
                    InputRef::Computed(*output)
                }
            }
            Aux::Solved { step, i } => InputRef::Solved(step_names[step].clone(), *i),
            Aux::Called { step, output, i } => {
                let name = call_names[&(*step, *output)].clone();
                let Step::Call { block: kind, .. } = &block.plan.steps[*step] else {
                    unreachable!()
                };
                if is_scalar(&callee_of(model, *kind).outputs[*output]) {
                    InputRef::CalledScalar(name)
                } else {
                    InputRef::Solved(name, *i)
                }
            }
        });
    }

    // Lengths of solve and product results by local name (to pass whole results or slices).
    let result_lens: HashMap<String, usize> = block
        .plan
        .steps
        .iter()
        .enumerate()
        .filter_map(|(si, s)| match s {
            Step::Solve { results, .. } | Step::Apply { results, .. } => {
                Some((step_names[&si].clone(), results.len()))
            }
            _ => None,
        })
        .collect();
    let mut printer = Printer::new(ctx, &prog, inputs, &mut scope);
    let mut body: Vec<TokenStream> = bindings;
    body.extend(printer.reciprocal_lets());
    if !body.is_empty() {
        body.push(blank());
    }
    let entry = |id: Id| -> Operand {
        match slot.get(&id) {
            Some(&k) => Operand::Input(k),
            None => Operand::Const(
                ctx.as_rational(id)
                    .expect("plan operands are symbols or constants"),
            ),
        }
    };
    let mut whats: HashMap<usize, &'static str> = HashMap::default();
    // A straight-line factorisation's pivots can vanish: results are checked like a numeric one's.
    let mut fallible = block.plan.straight_solves > 0;
    for (si, s) in block.plan.steps.iter().enumerate() {
        match s {
            Step::Compute { targets, .. } => {
                for &t in targets {
                    let k = slot[&t];
                    if let InputRef::ComputedLocal(name) = printer.inputs[k].clone() {
                        let Aux::Computed { output, .. } = &aux[k - group_inputs] else {
                            unreachable!()
                        };
                        let o = prog.outputs[*output];
                        printer.emit_needed(&[o], &mut body);
                        let (e, _) = printer.operand(&o);
                        let id = ident(&name);
                        body.push(quote!(let #id = #e;));
                    }
                }
            }
            Step::Factor {
                id,
                what,
                dim,
                matrix,
                ..
            } => {
                fallible = true;
                whats.insert(id.0, what);
                let ops: Vec<Operand> = matrix.iter().map(|&e| entry(e)).collect();
                printer.emit_needed(&ops, &mut body);
                let entries = ops.iter().map(|o| printer.operand(o).0);
                let name = ident(&step_names[&si]);
                body.push(blank());
                body.push(comment(&format!(
                    "The {what} matrix, LU-factorised (singular: `SystemError::Singular`)."
                )));
                let entries: Vec<TokenStream> = entries.collect();
                let rows = entries.chunks(*dim).map(|r| quote!([#(#r),*]));
                body.push(quote!(
                    let #name = lu(rows([#(#rows),*]), #what)?;
                ));
            }
            Step::Solve { factor, rhs, .. } => {
                let ops: Vec<Operand> = rhs.iter().map(|&e| entry(e)).collect();
                printer.emit_needed(&ops, &mut body);
                let entries = ops.iter().map(|o| printer.operand(o).0);
                let name = ident(&step_names[&si]);
                let fsi = block
                    .plan
                    .steps
                    .iter()
                    .position(|s| matches!(s, Step::Factor { id, .. } if id == factor))
                    .expect("factor before solve");
                let f = ident(&step_names[&fsi]);
                let what = whats[&factor.0];
                body.push(quote!(let #name = solve(&#f, [#(#entries),*], #what)?;));
            }
            Step::Matrix { cols, entries, .. } => {
                let ops: Vec<Operand> = entries.iter().map(|&e| entry(e)).collect();
                printer.emit_needed(&ops, &mut body);
                let entries: Vec<TokenStream> = ops.iter().map(|o| printer.operand(o).0).collect();
                let rows = entries.chunks(*cols).map(|r| quote!([#(#r),*]));
                let name = ident(&step_names[&si]);
                body.push(quote!(let #name = rows([#(#rows),*]);));
            }
            Step::Apply {
                matrix,
                transpose,
                vector,
                ..
            } => {
                let ops: Vec<Operand> = vector.iter().map(|&e| entry(e)).collect();
                printer.emit_needed(&ops, &mut body);
                let arg = vector_arg(&printer, &ops, &result_lens);
                let name = ident(&step_names[&si]);
                let msi = block
                    .plan
                    .steps
                    .iter()
                    .position(|s| matches!(s, Step::Matrix { id, .. } if id == matrix))
                    .expect("matrix before product");
                let m = ident(&step_names[&msi]);
                body.push(if *transpose {
                    quote!(let #name = #m.tr_mul(&#arg);)
                } else {
                    quote!(let #name = #m * #arg;)
                });
            }
            Step::Call { block: kind, .. } => {
                let callee = callee_of(model, *kind);
                let method = ident(kind.name());
                let args = callee
                    .inputs
                    .iter()
                    .filter_map(|&g| param_name(g))
                    .map(ident);
                let outs: Vec<TokenStream> = (0..callee.outputs.len())
                    .map(|k| match call_names.get(&(si, k)).map(String::as_str) {
                        Some("_") | None => quote!(_),
                        Some(name) => {
                            let id = ident(name);
                            quote!(#id)
                        }
                    })
                    .collect();
                let pat = if outs.len() == 1 {
                    outs[0].clone()
                } else {
                    quote!((#(#outs),*))
                };
                let q = if block_fallible(model, callee) {
                    fallible = true;
                    quote!(?)
                } else {
                    quote!()
                };
                body.push(comment(&format!(
                    "{}: the `{}` block.",
                    callee_what(*kind),
                    kind.name()
                )));
                body.push(quote!(let #pat = self.#method(#(#args),*) #q;));
            }
        }
    }
    if fallible {
        body.push(blank());
    }
    let out_ops: Vec<Operand> = prog.outputs[first_output..].to_vec();
    printer.emit_needed(&out_ops, &mut body);
    let mut at = 0;
    let mut out_values = Vec::new();
    let mut out_tys = Vec::new();
    let mut out_names = Vec::new();
    let mut slices = Vec::new();
    for o in &block.outputs {
        let ops = &out_ops[at..at + o.exprs.len()];
        at += o.exprs.len();
        let es: Vec<TokenStream> = ops.iter().map(|op| printer.operand(op).0).collect();
        let scalar = is_scalar(o);
        let value = match (o.rows, o.cols) {
            _ if scalar => es[0].clone(),
            (_, 1) => quote!(SVector::from([#(#es),*])),
            _ => {
                let rows = es.chunks(o.cols).map(|r| quote!([#(#r),*]));
                quote!(rows([#(#rows),*]))
            }
        };
        let name = scope.claim(&snake_case(&o.name));
        let id = ident(&name);
        slices.push(if scalar {
            quote!(&[#id])
        } else {
            quote!(#id.as_slice())
        });
        out_values.push(value);
        out_tys.push(shape_ty(scalar, o.rows, o.cols));
        out_names.push(id);
    }
    let single = block.outputs.len() == 1;
    let ret_ty = if single {
        out_tys[0].clone()
    } else {
        quote!((#(#out_tys),*))
    };
    let ret_value = if single {
        let id = &out_names[0];
        quote!(#id)
    } else {
        quote!((#(#out_names),*))
    };
    if fallible {
        for (id, v) in out_names.iter().zip(&out_values) {
            body.push(quote!(let #id = #v;));
        }
        let what = block.kind.name();
        body.push(quote!(finite(#what, &[#(#slices),*])?;));
        body.push(quote!(Ok(#ret_value)));
    } else if single {
        let v = &out_values[0];
        body.push(quote!(#v));
    } else {
        for (id, v) in out_names.iter().zip(&out_values) {
            body.push(quote!(let #id = #v;));
        }
        body.push(ret_value);
    }

    // Signature. Groups a called block reads are passed on, so they count as used.
    for kind in block.callees() {
        for &g in &callee_of(model, kind).inputs {
            group_used.insert(g, true);
        }
    }
    let mut args = Vec::new();
    for &g in &block.inputs {
        let used = group_used.get(&g).copied().unwrap_or(false);
        let Some(name) = param_name(g) else { continue };
        let ty = match g {
            InputGroup::Config => {
                let l = Literal::usize_unsuffixed(model.syms.config.len());
                quote!(&[f64; #l])
            }
            InputGroup::Lyapunov => quote!(&LyapunovConstants),
            InputGroup::SamplePeriod => quote!(f64),
            InputGroup::Actuators => dim_array(model.syms.actuators.len()),
            _ => dim_array(n),
        };
        let name = ident(&if used {
            name.to_string()
        } else {
            format!("_{name}")
        });
        args.push(quote!(#name: #ty));
    }
    let ret_ty = if fallible {
        quote!(Result<#ret_ty, SystemError>)
    } else {
        ret_ty
    };
    let flops = prog.flops();
    let solve = block.solve_cost();
    let mut doc: Vec<String> = vec![block.kind.doc().to_string(), String::new()];
    let outs_text: Vec<String> = block
        .outputs
        .iter()
        .map(|o| {
            format!(
                "`{}` ({})",
                o.name,
                shape_text(is_scalar(o), o.rows, o.cols)
            )
        })
        .collect();
    doc.push(if single {
        format!("Returns {}.", outs_text[0])
    } else {
        format!(
            "Returns `({})`: {}.",
            names_list(block),
            outs_text.join(", ")
        )
    });
    doc.push(String::new());
    let mut cost = flops_text(&flops, &solve);
    for kind in block.callees() {
        let (p, q) = model.block_cost(callee_of(model, kind));
        cost.push_str(&format!("; calls `{}` ({} flops)", kind.name(), p + q));
    }
    doc.push(format!("Cost: {cost}."));
    if fallible {
        doc.push(String::new());
        doc.push("# Errors".into());
        doc.push(String::new());
        doc.push(
            "`SystemError::Singular` when a factorised matrix is singular, \
             `SystemError::NonFinite` when a result is not finite."
                .into(),
        );
    }
    let docs = doc_lines(&doc);
    let method = ident(block.kind.name());
    let tokens = quote! {
        #docs
        pub fn #method(&self, #(#args),*) -> #ret_ty {
            #(#body)*
        }
    };
    Ok(BlockCode {
        text: crate::print::method_text(tokens),
        fallible,
        flops,
        solve,
    })
}

/// The vector argument of a dense product: a whole solve or product result (`kinv_y`), a run of
/// consecutive entries of one (`kinv_y.fixed_rows::<15>(0)`), or the entries themselves.
fn vector_arg(printer: &Printer, ops: &[Operand], lens: &HashMap<String, usize>) -> TokenStream {
    let entries: Option<Vec<(&str, usize)>> = ops.iter().map(|o| printer.solved_entry(o)).collect();
    if let Some(entries) = entries {
        let (name, first) = entries[0];
        let run = entries
            .iter()
            .enumerate()
            .all(|(k, &(s, i))| s == name && i == first + k);
        if run {
            let id = ident(name);
            if first == 0 && lens.get(name) == Some(&entries.len()) {
                return quote!(#id);
            }
            let (len, first) = (
                Literal::usize_unsuffixed(entries.len()),
                Literal::usize_unsuffixed(first),
            );
            return quote!(#id.fixed_rows::<#len>(#first));
        }
    }
    let es = ops.iter().map(|o| printer.operand(o).0);
    quote!(SVector::from([#(#es),*]))
}

/// The block a `Step::Call` names (the model builds callees before their callers).
fn callee_of(model: &Model, kind: nhpid_model::BlockKind) -> &Block {
    model
        .block(kind)
        .expect("a called block is part of the model")
}

/// Whether a block's method returns `Result`: it factorises (numerically or straight-line), or
/// calls a block that does.
fn block_fallible(model: &Model, block: &Block) -> bool {
    block.plan.straight_solves > 0
        || block.plan.steps.iter().any(|s| match s {
            Step::Factor { .. } => true,
            Step::Call { block: kind, .. } => block_fallible(model, callee_of(model, *kind)),
            _ => false,
        })
}

/// What a called block contributes, for the comment above the call.
fn callee_what(kind: nhpid_model::BlockKind) -> String {
    use nhpid_model::BlockKind::*;
    match kind {
        Rhs => "The closed loop `(v̇, ż)`".into(),
        Pid => "The control `γ`".into(),
        ProjectedGradient => "`P_{D*} dV`".into(),
        other => format!("The values of `{}`", other.name()),
    }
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
        InputGroup::Actuators => Some("u"),
        InputGroup::Params | InputGroup::Gains | InputGroup::Disturbance => None,
    }
}

fn names_list(block: &Block) -> String {
    block
        .outputs
        .iter()
        .map(|o| o.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn shape_text(scalar: bool, rows: usize, cols: usize) -> String {
    match (rows, cols) {
        _ if scalar => "scalar".into(),
        (r, 1) => format!("{r}-vector"),
        (r, c) => format!("{r}×{c}"),
    }
}

fn dim_array(n: usize) -> TokenStream {
    let l = Literal::usize_unsuffixed(n);
    quote!(&[f64; #l])
}

/// The label of an auxiliary symbol `aux:BLOCK:LABEL_i`.
fn aux_label(ctx: &nhpid_sym::Ctx, s: Id) -> String {
    let name = match ctx.node(s) {
        nhpid_sym::Node::Sym { name, .. } => name.to_string(),
        _ => "aux_0".into(),
    };
    let last = name.rsplit(':').next().unwrap_or(&name);
    match last.rfind('_') {
        Some(p) => last[..p].to_string(),
        None => last.to_string(),
    }
}

/// The local name an input wants and the expression that reads it.
fn input_source(names: &SystemNames, g: InputGroup, i: usize) -> (String, TokenStream) {
    let idx = Literal::usize_unsuffixed(i);
    match g {
        InputGroup::Config => (names.config_locals[i].clone(), quote!(q[#idx])),
        InputGroup::Velocity => (names.frame[i].clone(), quote!(v[#idx])),
        InputGroup::Integral => (format!("z_{}", names.frame[i]), quote!(z[#idx])),
        InputGroup::Params => {
            let f = ident(&names.param_fields[i]);
            (names.param_fields[i].clone(), quote!(self.#f))
        }
        InputGroup::Gains => {
            let g = ["kp", "kd", "ki"][i];
            let f = ident(g);
            (g.to_string(), quote!(self.#f))
        }
        InputGroup::Disturbance => (
            format!("d_{}", names.frame[i]),
            quote!(self.disturbance[#idx]),
        ),
        InputGroup::Covector => (format!("gamma_{}", names.frame[i]), quote!(gamma[#idx])),
        InputGroup::Lyapunov => {
            let c = ["alpha", "beta", "gamma", "sigma"][i];
            let f = ident(c);
            (format!("w_{c}"), quote!(c.#f))
        }
        InputGroup::SamplePeriod => ("period".to_string(), quote!(h)),
        InputGroup::Actuators => (names.inputs[i].clone(), quote!(u[#idx])),
    }
}
