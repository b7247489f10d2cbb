//! Phase 2, name: a local name for every value the method body binds.
//!
//! Names are claimed in one scope in a fixed order (used group inputs, factorisations and solve
//! results in step order, called blocks' outputs, computed auxiliaries read more than once; then
//! the [`Printer`](crate::expr::Printer) claims its temporaries and the outputs phase the
//! outputs), so the same block always gets the same names.

use super::collect::{Collected, Source, callee_of};
use crate::block::reserved_in;
use crate::expr::{InputRef, ident};
use crate::layout::SystemNames;
use crate::names::{Scope, output_local, snake_case};
use nhpid_model::{Block, InputGroup, Model, Step};
use nhpid_sym::{HashMap, Id};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The names of one method body.
pub struct Naming {
    pub scope: Scope,
    /// How the printer refers to each program input.
    pub refs: Vec<InputRef>,
    /// `let` statements reading the used group inputs (`let theta = q[2];`), in input order.
    pub bindings: Vec<TokenStream>,
    /// Whether the body reads each input group (unread groups are `_q` in the signature).
    pub group_used: HashMap<InputGroup, bool>,
    /// The local of each factorisation, bound matrix, solve and product, by plan step index.
    pub steps: HashMap<usize, String>,
    /// The local of each output of a called block, by `(plan step, output)`; `_` when the body
    /// reads none of it.
    pub calls: HashMap<(usize, usize), String>,
    /// Computed auxiliaries bound by their own `let`: target symbol → (local, program output).
    pub computed: HashMap<Id, (String, usize)>,
}

impl Naming {
    pub fn new(
        model: &Model,
        names: &SystemNames,
        block: &Block,
        collected: &Collected<'_>,
    ) -> Naming {
        let mut scope = Scope::new(&reserved_in(block));
        let mut refs = Vec::with_capacity(collected.inputs.len());
        let mut bindings = Vec::new();
        let mut group_used: HashMap<InputGroup, bool> = HashMap::default();
        for (k, (_, source)) in collected.inputs.iter().enumerate() {
            let &Source::Group { group, index } = source else {
                continue;
            };
            let used = collected.used(k);
            *group_used.entry(group).or_default() |= used;
            let (want, read) = input_source(names, group, index);
            refs.push(InputRef::Local(if used {
                let name = scope.claim(&want);
                let id = ident(&name);
                bindings.push(quote!(let #id = #read;));
                name
            } else {
                want
            }));
        }
        let mut steps = HashMap::default();
        for (si, s) in block.plan.steps.iter().enumerate() {
            let want = match s {
                Step::Factor { label, .. } | Step::Matrix { label, .. } => snake_case(label),
                Step::Solve { results, .. } | Step::Apply { results, .. } => {
                    snake_case(&aux_label(model.ctx(), results[0]))
                }
                Step::Compute { .. } | Step::Call { .. } => continue,
            };
            steps.insert(si, scope.claim(&want));
        }
        let mut calls: HashMap<(usize, usize), String> = HashMap::default();
        for (k, (_, source)) in collected.inputs.iter().enumerate() {
            let &Source::Called {
                step,
                callee,
                output,
                ..
            } = source
            else {
                continue;
            };
            let entry = calls.entry((step, output)).or_insert_with(|| "_".into());
            if collected.used(k) && entry == "_" {
                *entry = scope.claim(&call_local(block, callee_of(model, callee), output));
            }
        }
        let mut computed = HashMap::default();
        for (k, (symbol, source)) in collected.inputs.iter().enumerate() {
            refs.extend(match source {
                Source::Group { .. } => None,
                &Source::Computed {
                    output,
                    label,
                    index,
                } => Some(if collected.used(k) {
                    // A computed auxiliary read by the program itself gets its own `let`.
                    let name = scope.claim(&format!("{}_{index}", snake_case(label)));
                    computed.insert(*symbol, (name.clone(), output));
                    InputRef::ComputedLocal(name)
                } else {
                    InputRef::Computed(output)
                }),
                Source::Solved { step, index } => {
                    Some(InputRef::Solved(steps[step].clone(), *index))
                }
                &Source::Called {
                    step,
                    callee,
                    output,
                    index,
                } => {
                    let name = calls[&(step, output)].clone();
                    Some(if callee_of(model, callee).outputs[output].scalar {
                        InputRef::CalledScalar(name)
                    } else {
                        InputRef::Solved(name, index)
                    })
                }
            });
        }
        Naming {
            scope,
            refs,
            bindings,
            group_used,
            steps,
            calls,
            computed,
        }
    }
}

/// The local of output `output` of a called block: the output's own name or, when the caller
/// returns an output of that name (`observe` returns the control `gamma` it reads from `pid`),
/// the callee's name first (`pid_gamma`), so the caller's output keeps the quantity's name
/// rather than a counter suffix.
fn call_local(caller: &Block, callee: &Block, output: usize) -> String {
    let own = output_local(&callee.outputs[output].name);
    if caller.outputs.iter().any(|o| output_local(&o.name) == own) {
        format!("{}_{own}", callee.kind.name())
    } else {
        own
    }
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
pub fn input_source(names: &SystemNames, g: InputGroup, i: usize) -> (String, TokenStream) {
    let idx = Literal::usize_unsuffixed(i);
    match g {
        InputGroup::Config => (names.config_locals[i].clone(), quote!(q[#idx])),
        InputGroup::Velocity => (names.frame[i].clone(), quote!(v[#idx])),
        InputGroup::Integral => (format!("z_{}", names.frame[i]), quote!(z[#idx])),
        // A field, or the spec's value when the parameters are fixed (`let m = 1.0;`, which the
        // compiler folds into every use).
        InputGroup::Params => (names.param_fields[i].clone(), names.param_value(i)),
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
        InputGroup::Time => ("time".to_string(), quote!(t)),
        InputGroup::Actuators => (names.inputs[i].clone(), quote!(u[#idx])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::tests::model;
    use nhpid_model::BlockKind;

    fn naming(spec: &str, kind: BlockKind) -> Naming {
        let m = model(spec);
        let names = SystemNames::new(&m);
        let b = m.block(kind).unwrap();
        let c = Collected::new(&m, b, m.program(kind).unwrap().unwrap());
        Naming::new(&m, &names, b, &c)
    }

    #[test]
    fn only_read_inputs_are_bound() {
        // The unicycle's metric is constant: it reads no configuration entry.
        let n = naming("unicycle", BlockKind::Metric);
        assert!(n.bindings.iter().all(|b| !b.to_string().contains("q [")));
        assert_eq!(n.group_used.get(&InputGroup::Config), Some(&false));
        let n = naming("unicycle", BlockKind::Constraints);
        let lets: Vec<String> = n.bindings.iter().map(|b| b.to_string()).collect();
        assert_eq!(lets, ["let theta = q [2] ;"]);
        assert_eq!(n.group_used.get(&InputGroup::Config), Some(&true));
    }

    #[test]
    fn one_ref_per_program_input_and_steps_named() {
        // The reduced route factorises: its factorisation and solves get names.
        let m = model("ntrailer/ntrailer_1");
        let names = SystemNames::new(&m);
        let b = m.block(BlockKind::Rhs).unwrap();
        let prog = m.program(BlockKind::Rhs).unwrap().unwrap();
        let c = Collected::new(&m, b, prog);
        let n = Naming::new(&m, &names, b, &c);
        assert_eq!(n.refs.len(), prog.inputs.len());
        let named = b
            .plan
            .steps
            .iter()
            .filter(|s| !matches!(s, Step::Compute { .. } | Step::Call { .. }))
            .count();
        assert_eq!(n.steps.len(), named);
        // Names are unique in the scope.
        let mut all: Vec<&String> = n.steps.values().collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), named);
    }

    #[test]
    fn unread_call_outputs_are_underscores() {
        // `lyapunov_rate` calls `rhs` and reads both of its outputs.
        let n = naming("unicycle", BlockKind::LyapunovRate);
        assert!(!n.calls.is_empty());
        assert!(n.calls.values().all(|c| c != "_"), "{:?}", n.calls);
    }

    #[test]
    fn labels_of_auxiliaries() {
        let mut cx = nhpid_sym::Ctx::new();
        let s = cx.symbol("aux:rhs:kinv_y_3", nhpid_sym::SymbolKind::Auxiliary);
        assert_eq!(aux_label(&cx, s), "kinv_y");
    }
}
