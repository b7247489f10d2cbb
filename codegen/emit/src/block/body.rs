//! Phases 3 and 4, steps and outputs: the statements of a method body.
//!
//! The steps phase walks the plan in order, emitting each step once its inputs are bound (the
//! printer emits the temporaries a step needs just before it); the outputs phase builds the
//! returned values, checking them when the method can fail.

use super::collect::callee_of;
use super::naming::Naming;
use super::{blank, comment, param_name};
use crate::expr::{Named, Printer, ident, tree};
use crate::target::Target;
use nhpid_model::{Block, BlockKind, FactorId, MatrixId, Model, Output, Step};
use nhpid_sym::{HashMap, Id, Operand};
use proc_macro2::{Literal, TokenStream};
use quote::quote;
use syn::Expr;

/// The statements of a body as the phases append them.
pub struct Body<'p, 'a> {
    pub printer: Printer<'p>,
    pub statements: Vec<TokenStream>,
    /// Whether the method returns `Result`: set by a factorisation, a straight-line solve or a
    /// call of a fallible block.
    pub fallible: bool,
    /// Program input index of each symbol (plan operands are symbols or constants).
    slot: HashMap<Id, usize>,
    model: &'a Model,
    block: &'a Block,
}

/// What the outputs phase hands the signature phase.
pub struct Returned {
    /// The method's return type (before wrapping in `Result`).
    pub ty: TokenStream,
}

impl<'p, 'a> Body<'p, 'a> {
    /// The body of `block` with the bindings of `naming` and the printer's reciprocals first.
    pub fn new(model: &'a Model, block: &'a Block, printer: Printer<'p>, naming: &Naming) -> Self {
        let mut statements = naming.bindings.clone();
        statements.extend(printer.reciprocal_lets());
        if !statements.is_empty() {
            statements.push(blank());
        }
        let slot = printer
            .prog
            .inputs
            .iter()
            .enumerate()
            .map(|(i, &s)| (s, i))
            .collect();
        Body {
            printer,
            statements,
            // A straight-line factorisation's pivots can vanish: its results are checked like a
            // numeric one's.
            fallible: block.plan.straight_solves > 0,
            slot,
            model,
            block,
        }
    }

    /// Phase 3: every plan step, in order.
    pub fn steps(&mut self, naming: &Naming) {
        for (si, s) in self.block.plan.steps.iter().enumerate() {
            match s {
                Step::Compute { targets, .. } => self.compute(targets, naming),
                Step::Factor {
                    what, dim, matrix, ..
                } => self.factor(&naming.steps[&si], what, *dim, matrix),
                Step::Solve { factor, rhs, .. } => {
                    let (f, what) = self.factor_of(*factor, naming);
                    self.solve(&naming.steps[&si], &f, what, rhs)
                }
                Step::Matrix { cols, entries, .. } => {
                    self.matrix(&naming.steps[&si], *cols, entries)
                }
                Step::Apply {
                    matrix,
                    transpose,
                    vector,
                    ..
                } => {
                    let m = self.matrix_of(*matrix, naming);
                    self.apply(&naming.steps[&si], &m, *transpose, vector, naming)
                }
                Step::Call { block: kind, .. } => self.call(si, *kind, naming),
            }
        }
        if self.fallible {
            self.statements.push(blank());
        }
    }

    /// A plan operand as a program operand.
    fn entry(&self, id: Id) -> Operand {
        match self.slot.get(&id) {
            Some(&k) => Operand::Input(k),
            None => Operand::Const(
                self.model
                    .ctx()
                    .as_rational(id)
                    .expect("plan operands are symbols or constants"),
            ),
        }
    }

    /// The entries of `ids` as trees, after the temporaries they need.
    fn entries(&mut self, ids: &[Id]) -> Vec<Expr> {
        let ops: Vec<Operand> = ids.iter().map(|&e| self.entry(e)).collect();
        self.printer.emit_needed(&ops, &mut self.statements);
        ops.iter().map(|o| self.printer.operand_tree(o)).collect()
    }

    /// The local of the first plan step `f` accepts, with what `f` returns for it.
    fn local_of<T>(&self, naming: &Naming, f: impl Fn(&Step) -> Option<T>) -> Option<(String, T)> {
        self.block
            .plan
            .steps
            .iter()
            .enumerate()
            .find_map(|(si, s)| {
                let t = f(s)?;
                Some((naming.steps[&si].clone(), t))
            })
    }

    /// The local and the `what` of the factorisation `id` (a factor step precedes its solves).
    fn factor_of(&self, id: FactorId, naming: &Naming) -> (String, &'static str) {
        self.local_of(naming, |s| match s {
            Step::Factor { id: f, what, .. } if *f == id => Some(*what),
            _ => None,
        })
        .expect("factor before solve")
    }

    /// The local of the bound matrix `id` (a matrix step precedes its products).
    fn matrix_of(&self, id: MatrixId, naming: &Naming) -> String {
        self.local_of(naming, |s| {
            matches!(s, Step::Matrix { id: m, .. } if *m == id).then_some(())
        })
        .expect("matrix before product")
        .0
    }

    /// Computed auxiliaries read more than once get their `let` where the step is, and never
    /// as a copy of another name (`let gamma_0 = t_bd1540;`): a value that is only bound for
    /// its repeated use takes the auxiliary's name instead of a hashed one, and an auxiliary that
    /// is an input or an already named value is read as that name.
    fn compute(&mut self, targets: &[Id], naming: &Naming) {
        for t in targets {
            let Some((name, output)) = naming.computed.get(t) else {
                continue;
            };
            let o = self.printer.prog.outputs[*output];
            let slot = self.slot[t];
            match self.printer.name_of(&o) {
                Named::Hashed(i) => self.printer.bound[i] = Some(name.clone()),
                Named::As(source) => {
                    self.printer.emit_needed(&[o], &mut self.statements);
                    self.printer.inputs[slot] = source;
                    continue;
                }
                Named::Expression => {}
            }
            self.printer.emit_needed(&[o], &mut self.statements);
            if self.printer.bound_name(&o) == Some(name.as_str()) {
                continue; // its own `let` is the auxiliary's
            }
            let (e, _) = self.printer.operand(&o);
            let id = ident(name);
            self.statements.push(quote!(let #id = #e;));
        }
    }

    fn factor(&mut self, name: &str, what: &str, dim: usize, matrix: &[Id]) {
        self.fallible = true;
        let entries = self.entries(matrix);
        let name = ident(name);
        self.statements.push(blank());
        self.statements.push(comment(&format!(
            "The {what} matrix, LU-factorised (singular: `{}::Singular`).",
            self.printer.target.error_name()
        )));
        let m = self.printer.place(tree::rows(entries, dim));
        self.statements.push(quote!(let #name = lu(#m, #what)?;));
    }

    fn solve(&mut self, name: &str, factor: &str, what: &str, rhs: &[Id]) {
        let entries = self.entries(rhs);
        let (name, f) = (ident(name), ident(factor));
        let b = self.printer.place(tree::array(entries));
        self.statements
            .push(quote!(let #name = solve(&#f, #b, #what)?;));
    }

    fn matrix(&mut self, name: &str, cols: usize, entries: &[Id]) {
        let entries = self.entries(entries);
        let m = self.printer.place(tree::rows(entries, cols));
        let name = ident(name);
        self.statements.push(quote!(let #name = #m;));
    }

    fn apply(&mut self, name: &str, matrix: &str, transpose: bool, vector: &[Id], naming: &Naming) {
        let ops: Vec<Operand> = vector.iter().map(|&e| self.entry(e)).collect();
        self.printer.emit_needed(&ops, &mut self.statements);
        let arg = vector_arg(&self.printer, &ops, &result_lens(self.block, naming));
        let (name, m) = (ident(name), ident(matrix));
        self.statements.push(if transpose {
            quote!(let #name = #m.tr_mul(&#arg);)
        } else {
            quote!(let #name = #m * #arg;)
        });
    }

    fn call(&mut self, si: usize, kind: BlockKind, naming: &Naming) {
        let callee = callee_of(self.model, kind);
        let method = ident(kind.name());
        let args = callee
            .inputs
            .iter()
            .filter_map(|&g| param_name(g))
            .map(ident);
        let outs: Vec<TokenStream> = (0..callee.outputs.len())
            .map(|k| match naming.calls.get(&(si, k)).map(String::as_str) {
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
        let q = if block_fallible(self.model, callee) {
            self.fallible = true;
            quote!(?)
        } else {
            quote!()
        };
        self.statements.push(comment(&format!(
            "{}: the `{}` block.",
            callee_what(kind),
            kind.name()
        )));
        self.statements
            .push(quote!(let #pat = self.#method(#(#args),*) #q;));
    }

    /// Phase 4: the returned values, checked when the method can fail. Claims the outputs'
    /// names in `naming`'s scope.
    pub fn outputs(&mut self, naming: &mut Naming) -> Returned {
        let first = self.printer.prog.outputs.len() - self.block.output_len();
        let out_ops: Vec<Operand> = self.printer.prog.outputs[first..].to_vec();
        self.printer.emit_needed(&out_ops, &mut self.statements);
        let mut at = 0;
        let mut values = Vec::new();
        let mut tys = Vec::new();
        let mut ids = Vec::new();
        let mut slices = Vec::new();
        for o in &self.block.outputs {
            let ops = &out_ops[at..at + o.exprs.len()];
            at += o.exprs.len();
            let es: Vec<Expr> = ops.iter().map(|op| self.printer.operand_tree(op)).collect();
            values.push(self.printer.place(output_value(o, es)));
            let id = ident(&naming.scope.claim(&crate::names::output_local(&o.name)));
            slices.push(if o.scalar {
                quote!(&[#id])
            } else {
                quote!(#id.as_slice())
            });
            tys.push(shape_ty(o, self.printer.target));
            ids.push(id);
        }
        let single = self.block.outputs.len() == 1;
        let ty = if single {
            tys[0].clone()
        } else {
            quote!((#(#tys),*))
        };
        let tuple = if single {
            let id = &ids[0];
            quote!(#id)
        } else {
            quote!((#(#ids),*))
        };
        if self.fallible {
            for (id, v) in ids.iter().zip(&values) {
                self.statements.push(quote!(let #id = #v;));
            }
            let what = self.block.kind.name();
            self.statements
                .push(quote!(finite(#what, &[#(#slices),*])?;));
            self.statements.push(quote!(Ok(#tuple)));
        } else if single {
            self.statements.push(values[0].clone());
        } else {
            for (id, v) in ids.iter().zip(&values) {
                self.statements.push(quote!(let #id = #v;));
            }
            self.statements.push(tuple);
        }
        Returned { ty }
    }
}

/// One output's value from its entries: a scalar, an `SVector` or a matrix by rows.
fn output_value(o: &Output, mut es: Vec<Expr>) -> Expr {
    match (o.rows, o.cols) {
        _ if o.scalar => es.swap_remove(0),
        (_, 1) => tree::svector(es),
        _ => tree::rows(es, o.cols),
    }
}

/// The Rust type of one output.
pub fn shape_ty(o: &Output, target: Target) -> TokenStream {
    let (r, c) = (
        Literal::usize_unsuffixed(o.rows),
        Literal::usize_unsuffixed(o.cols),
    );
    let real = target.real();
    match (o.rows, o.cols) {
        _ if o.scalar => quote!(#real),
        (_, 1) => quote!(SVector<#real, #r>),
        _ => quote!(SMatrix<#real, #r, #c>),
    }
}

/// Lengths of solve and product results by local name (to pass whole results or slices).
fn result_lens(block: &Block, naming: &Naming) -> HashMap<String, usize> {
    block
        .plan
        .steps
        .iter()
        .enumerate()
        .filter_map(|(si, s)| match s {
            Step::Solve { results, .. } | Step::Apply { results, .. } => {
                Some((naming.steps[&si].clone(), results.len()))
            }
            _ => None,
        })
        .collect()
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
    let es = ops.iter().map(|o| printer.operand_tree(o)).collect();
    printer.place(tree::svector(es))
}

/// Whether a block's method returns `Result`: it factorises (numerically or straight-line), or
/// calls a block that does.
pub fn block_fallible(model: &Model, block: &Block) -> bool {
    block.plan.straight_solves > 0
        || block.plan.steps.iter().any(|s| match s {
            Step::Factor { .. } => true,
            Step::Call { block: kind, .. } => block_fallible(model, callee_of(model, *kind)),
            _ => false,
        })
}

/// What a called block contributes, for the comment above the call.
fn callee_what(kind: BlockKind) -> String {
    match kind {
        BlockKind::Rhs => "The closed loop `(v̇, ż)`".into(),
        BlockKind::Pid => "The control `γ`".into(),
        BlockKind::ProjectedGradient => "`P_{D*} dV`".into(),
        BlockKind::ProjectionFactor => "The factorisation of the projections".into(),
        other => format!("The values of `{}`", other.name()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::collect::Collected;
    use crate::block::tests::model;
    use crate::layout::SystemNames;

    /// The statements of `kind`'s body after the steps and outputs phases, and whether it is
    /// fallible.
    fn body(spec: &str, kind: BlockKind) -> (String, bool, String) {
        let m = model(spec);
        let names = SystemNames::new(&m);
        let b = m.block(kind).unwrap();
        let prog = m.program(kind).unwrap().unwrap();
        let c = Collected::new(&m, b, prog);
        let mut naming = Naming::new(&m, &names, b, &c);
        let printer = Printer::new(
            m.ctx(),
            prog,
            naming.refs.clone(),
            &mut naming.scope,
            Target::SIMULATION,
        );
        let mut body = Body::new(&m, b, printer, &naming);
        body.steps(&naming);
        let r = body.outputs(&mut naming);
        let text: Vec<String> = body.statements.iter().map(|s| s.to_string()).collect();
        (text.join("\n"), body.fallible, r.ty.to_string())
    }

    #[test]
    fn a_closed_form_block_returns_its_values() {
        let (text, fallible, ty) = body("unicycle", BlockKind::Morse);
        assert!(!fallible);
        assert_eq!(ty, "f64");
        assert!(!text.contains("finite"), "{text}");
    }

    #[test]
    fn a_factorising_block_checks_and_wraps_its_results() {
        let (text, fallible, ty) = body("ntrailer/ntrailer_1", BlockKind::Rhs);
        assert!(fallible);
        assert_eq!(ty, "(SVector < f64 , 4 > , SVector < f64 , 4 >)");
        assert!(text.contains("finite (\"rhs\""), "{text}");
        assert!(text.trim_end().ends_with("Ok ((v_dot , z_dot))"), "{text}");
    }

    #[test]
    fn a_call_is_commented_and_its_errors_propagate() {
        let (text, fallible, _) = body("ntrailer/ntrailer_1", BlockKind::LyapunovRate);
        assert!(fallible, "rhs factorises, so lyapunov_rate can fail");
        assert!(text.contains("the `rhs` block"), "{text}");
        assert!(text.contains("self . rhs (q , v , z) ?"), "{text}");
    }

    #[test]
    fn a_kkt_block_factorises_then_solves() {
        let src = std::fs::read_to_string(crate::block::tests::spec_path("unicycle")).unwrap();
        let sys = nhpid_spec::load(&src).unwrap().system;
        let opts = nhpid_model::ModelOptions {
            route: Some(nhpid_model::RouteKind::KKT),
            ..Default::default()
        };
        let m = Model::new(&sys, &opts).unwrap();
        let names = SystemNames::new(&m);
        let b = m.block(BlockKind::Rhs).unwrap();
        let prog = m.program(BlockKind::Rhs).unwrap().unwrap();
        let c = Collected::new(&m, b, prog);
        let mut naming = Naming::new(&m, &names, b, &c);
        let printer = Printer::new(
            m.ctx(),
            prog,
            naming.refs.clone(),
            &mut naming.scope,
            Target::SIMULATION,
        );
        let mut body = Body::new(&m, b, printer, &naming);
        body.steps(&naming);
        let text: Vec<String> = body.statements.iter().map(|s| s.to_string()).collect();
        let text = text.join("\n");
        // The matrix is one spliced tree (`lu(__nhpid_expr!(k), …)` in the tokens).
        let lu = text.find("= lu (__nhpid_expr !").expect("a factorisation");
        let solve = text.find("= solve (&").expect("a solve");
        assert!(lu < solve, "{text}");
        assert!(body.fallible);
    }
}
