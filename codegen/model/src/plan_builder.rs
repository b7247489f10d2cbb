//! The builder of one block's plan: its steps, and stable names for their auxiliaries.

use crate::matrix::Mat;
use crate::plan::{Block, FactorId, MatrixId, Step};
use nhpid_sym::{Ctx, Id, SymbolKind};

/// Accumulates the steps of one block's plan, naming auxiliary symbols stably (`aux:BLOCK:LABELi`).
pub struct PlanBuilder {
    block: &'static str,
    pub steps: Vec<Step>,
    /// Labels taken (a set: the recursive route makes thousands of auxiliaries per plan).
    labels: nhpid_sym::HashSet<String>,
    factors: usize,
    /// `(rows, cols)` of each bound matrix.
    matrices: Vec<(usize, usize)>,
    /// Straight-line factorisations written into the steps ([`Factorisation`]).
    pub straight_solves: usize,
}

impl PlanBuilder {
    pub fn new(block: &'static str) -> Self {
        PlanBuilder {
            block,
            steps: Vec::new(),
            labels: Default::default(),
            factors: 0,
            matrices: Vec::new(),
            straight_solves: 0,
        }
    }

    fn unique_label(&mut self, label: &str) -> String {
        let mut l = label.to_string();
        let mut k = 1;
        while self.labels.contains(&l) {
            k += 1;
            l = format!("{label}{k}");
        }
        self.labels.insert(l.clone());
        l
    }

    /// Materialise `exprs` into auxiliary symbols. Rational constants stay constants; an
    /// irrational one (`sqrt(2)`, `sin(1)`) is bound like any other value, since a plan operand
    /// is a symbol or a number that evaluators and emitters can write without evaluating.
    pub fn compute(&mut self, ctx: &mut Ctx, label: &str, exprs: &[Id]) -> Vec<Id> {
        let label = self.unique_label(label);
        let mut targets = Vec::new();
        let mut values = Vec::new();
        let out = exprs
            .iter()
            .enumerate()
            .map(|(i, &e)| {
                if ctx.as_rational(e).is_some() {
                    e
                } else {
                    let s = ctx.symbol(
                        &format!("aux:{}:{label}_{i}", self.block),
                        SymbolKind::Auxiliary,
                    );
                    targets.push(s);
                    values.push(e);
                    s
                }
            })
            .collect();
        if !targets.is_empty() {
            self.steps.push(Step::Compute {
                label,
                targets,
                exprs: values,
            });
        }
        out
    }

    /// LU-factorise a `dim × dim` matrix given by expressions.
    pub fn factor(
        &mut self,
        ctx: &mut Ctx,
        label: &str,
        what: &'static str,
        dim: usize,
        entries: &[Id],
    ) -> FactorId {
        let matrix = self.compute(ctx, label, entries);
        let id = FactorId(self.factors);
        self.factors += 1;
        let label = self.unique_label(&format!("{label}_lu"));
        self.steps.push(Step::Factor {
            id,
            label,
            what,
            dim,
            matrix,
        });
        id
    }

    /// `len` fresh auxiliaries `aux:BLOCK:LABEL_i` for a step's results, under a unique label.
    fn result_symbols(&mut self, ctx: &mut Ctx, label: &str, len: usize) -> Vec<Id> {
        let label = self.unique_label(label);
        (0..len)
            .map(|i| {
                ctx.symbol(
                    &format!("aux:{}:{label}_{i}", self.block),
                    SymbolKind::Auxiliary,
                )
            })
            .collect()
    }

    /// `M⁻¹ rhs` with a factorisation; returns the auxiliary symbols of the result.
    pub fn solve(&mut self, ctx: &mut Ctx, factor: FactorId, label: &str, rhs: &[Id]) -> Vec<Id> {
        let rhs = self.compute(ctx, &format!("{label}_rhs"), rhs);
        let results = self.result_symbols(ctx, label, rhs.len());
        self.steps.push(Step::Solve {
            factor,
            rhs,
            results: results.clone(),
        });
        results
    }

    /// Bind a matrix for dense products ([`Step::Apply`]). An empty matrix (no constraints:
    /// `Ȧ` is `0 × n`) binds nothing; its products are empty or zero.
    pub fn matrix(&mut self, ctx: &mut Ctx, label: &str, m: &Mat) -> MatrixId {
        let id = MatrixId(self.matrices.len());
        self.matrices.push((m.rows, m.cols));
        if m.rows * m.cols == 0 {
            return id;
        }
        let entries = self.compute(ctx, &format!("{label}_entries"), &m.data);
        let label = self.unique_label(label);
        self.steps.push(Step::Matrix {
            id,
            label,
            rows: m.rows,
            cols: m.cols,
            entries,
        });
        id
    }

    /// `M v` (`Mᵀ v` when `transpose`) with a bound matrix; returns the result's auxiliaries.
    pub fn apply(
        &mut self,
        ctx: &mut Ctx,
        matrix: MatrixId,
        transpose: bool,
        label: &str,
        v: &[Id],
    ) -> Vec<Id> {
        let (r, c) = self.matrices[matrix.0];
        let (inner, outer) = if transpose { (r, c) } else { (c, r) };
        assert_eq!(v.len(), inner, "matrix–vector shapes");
        if inner * outer == 0 {
            return (0..outer).map(|_| ctx.zero()).collect();
        }
        let vector = self.compute(ctx, &format!("{label}_arg"), v);
        let results = self.result_symbols(ctx, label, outer);
        self.steps.push(Step::Apply {
            matrix,
            transpose,
            vector,
            results: results.clone(),
        });
        results
    }

    /// Evaluate `callee` (an already built block) with this block's inputs; returns the
    /// auxiliaries of its outputs, flattened. The caller must read every input group the callee
    /// reads.
    pub fn call(&mut self, ctx: &mut Ctx, callee: &crate::plan::Block) -> Vec<Id> {
        let results = self.result_symbols(ctx, callee.name(), callee.output_len());
        self.push_call(callee, results)
    }

    /// [`Self::call`] of a block whose outputs are auxiliaries of its own plan (a helper's
    /// entries), each result named in this block as the auxiliary it stands for: the helper's
    /// `aux:projection_factor:rkkt_inv_3` is `aux:pid:rkkt_inv_3` here, the name `pid`'s own
    /// factorisation gave it. Symbols order the canonical sums, so the solves keep their
    /// operand order (and their instruction count).
    pub(crate) fn call_renamed(&mut self, ctx: &mut Ctx, callee: &Block) -> Vec<Id> {
        let mut labels: Vec<(String, String)> = Vec::new();
        let results = callee
            .output_exprs()
            .into_iter()
            .map(|e| {
                let name = match ctx.node(e) {
                    nhpid_sym::Node::Sym { name, .. } => name.to_string(),
                    _ => unreachable!("a helper's outputs are auxiliaries of its plan"),
                };
                let last = name.rsplit(':').next().unwrap_or(&name);
                let (label, index) = last.rsplit_once('_').expect("aux:BLOCK:LABEL_i");
                let label = match labels.iter().find(|(l, _)| l == label) {
                    Some((_, unique)) => unique.clone(),
                    None => {
                        let unique = self.unique_label(label);
                        labels.push((label.to_string(), unique.clone()));
                        unique
                    }
                };
                ctx.symbol(
                    &format!("aux:{}:{label}_{index}", self.block),
                    SymbolKind::Auxiliary,
                )
            })
            .collect();
        self.push_call(callee, results)
    }

    fn push_call(&mut self, callee: &Block, results: Vec<Id>) -> Vec<Id> {
        // Callers read results entry by entry; matrices would need a layout convention.
        assert!(
            callee.outputs.iter().all(|o| o.cols == 1),
            "a called block returns scalars and vectors"
        );
        assert_eq!(results.len(), callee.output_len());
        self.steps.push(Step::Call {
            block: callee.kind,
            results: results.clone(),
        });
        results
    }
}
