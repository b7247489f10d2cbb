//! The metric (`metric` matrix or `kinetic` energy) and the one-forms (`constraint`, `input`): sizes, symmetry, velocity degrees.

use super::*;

impl Cx {
    pub(super) fn metric(&mut self, m: &MetricExpr) -> Option<Metric> {
        let n = self.n();
        let frame = self.frame_list();
        let size_note = format!("the frame has n = {n} velocities: {frame}");
        let ctx = CONFIG_ONLY("the metric");
        match m {
            MetricExpr::Diag(es, span) => {
                let entries: Vec<Option<Expr>> = es.iter().map(|e| self.resolve(e, ctx)).collect();
                if self.space_broken {
                    return None;
                }
                if es.len() != n {
                    self.err(
                        Diagnostic::error(
                            codes::METRIC_SIZE,
                            format!("the metric needs {n} diagonal entries, found {}", es.len()),
                            *span,
                        )
                        .with_label(&plural(es.len(), "entry", "entries"))
                        .with_note(&size_note),
                    );
                    return None;
                }
                let entries: Vec<Expr> = entries.into_iter().collect::<Option<_>>()?;
                let rows = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| {
                                if i == j {
                                    entries[i].clone()
                                } else {
                                    Expr::Num(Number::ZERO)
                                }
                            })
                            .collect()
                    })
                    .collect();
                Some(Metric::Matrix {
                    entries: rows,
                    span: *span,
                })
            }
            MetricExpr::Matrix(rows, span) => {
                let resolved: Vec<Vec<Option<Expr>>> = rows
                    .iter()
                    .map(|(r, _)| r.iter().map(|e| self.resolve(e, ctx)).collect())
                    .collect();
                if self.space_broken {
                    return None;
                }
                let mut ok = true;
                if rows.len() != n {
                    ok = false;
                    self.err(
                        Diagnostic::error(
                            codes::METRIC_SIZE,
                            format!("the metric needs {n} rows, found {}", rows.len()),
                            *span,
                        )
                        .with_label(&format!("{} rows", rows.len()))
                        .with_note(&size_note),
                    );
                }
                for (r, rspan) in rows {
                    if r.len() != n {
                        ok = false;
                        self.err(
                            Diagnostic::error(
                                codes::METRIC_SIZE,
                                format!("a metric row needs {n} entries, found {}", r.len()),
                                *rspan,
                            )
                            .with_label(&plural(r.len(), "entry", "entries"))
                            .with_note(&size_note),
                        );
                    }
                }
                if !ok {
                    return None;
                }
                let entries: Vec<Vec<Expr>> = resolved
                    .into_iter()
                    .map(|r| r.into_iter().collect::<Option<Vec<_>>>())
                    .collect::<Option<_>>()?;
                for i in 0..n {
                    for j in i + 1..n {
                        // structurally, with `let`s seen through (`let c = …; [[1, c], [c', 1]]`)
                        if entries[i][j].inlined() != entries[j][i].inlined() {
                            self.err(
                                Diagnostic::error(codes::METRIC_ASYMMETRIC, "the metric is not symmetric", rows[i].0[j].span)
                                    .with_label(&format!("entry [{i}][{j}]"))
                                    .with_secondary(rows[j].0[i].span, &format!("differs from entry [{j}][{i}]"))
                                    .with_help("a metric is symmetric: write the same expression in both places"),
                            );
                            return None;
                        }
                    }
                }
                Some(Metric::Matrix {
                    entries,
                    span: *span,
                })
            }
        }
    }

    pub(super) fn kinetic(&mut self, e: &ast::Expr) -> Option<Metric> {
        let value = self.resolve(e, WITH_VELOCITIES("the kinetic energy"))?;
        if !matches!(degree(&value), Deg::Poly(2, 2)) {
            let (span, label) = offending_term(e, &value, 2);
            self.err(
                Diagnostic::error(
                    codes::NOT_QUADRATIC,
                    "the kinetic energy is not quadratic in the frame velocities",
                    span,
                )
                .with_label(&label)
                .with_help(&format!(
                    "every term must be a product of exactly two of {}",
                    self.frame_list()
                )),
            );
            return None;
        }
        Some(Metric::Kinetic(Spanned {
            value,
            span: e.span,
        }))
    }

    pub(super) fn constraint(&mut self, e: &ast::Expr) -> Option<Expr> {
        self.one_form(
            e,
            "constraint",
            WITH_VELOCITIES("a constraint"),
            "a constraint is a one-form ω(v) = 0, linear in the velocities",
        )
    }

    /// `input NAME = EXPR;`: the same linear-in-velocities form as a constraint (the covector
    /// `b_i` is read off the coefficients), with a name unique among the inputs.
    pub(super) fn input(&mut self, name: &Ident, e: &ast::Expr, seen: &[Input]) -> Option<Input> {
        if let Some(why) = self.reserved(&name.name) {
            self.err(
                Diagnostic::error(
                    codes::RESERVED_NAME,
                    format!("`{}` is reserved: it is {why}", name.name),
                    name.span,
                )
                .with_label("cannot be used as an input name")
                .with_help(&format!("choose another name, e.g. `{}_`", name.name)),
            );
            return None;
        }
        if let Some(first) = seen.iter().find(|i| i.name == name.name) {
            self.err(
                Diagnostic::error(
                    codes::DUPLICATE_NAME,
                    format!("the input `{}` is defined twice", name.name),
                    name.span,
                )
                .with_label("redefined here")
                .with_secondary(first.name_span, "first defined here")
                .with_help("every input needs its own name"),
            );
            return None;
        }
        let value = self.one_form(
            e,
            "input",
            WITH_VELOCITIES("an input"),
            "an input is a force covector written as a one-form b(v), linear in the velocities",
        )?;
        Some(Input {
            name: name.name.clone(),
            name_span: name.span,
            form: Spanned {
                value,
                span: e.span,
            },
            limit: None,
        })
    }

    /// A one-form: linear (homogeneous of degree 1) in the frame velocities.
    pub(super) fn one_form(
        &mut self,
        e: &ast::Expr,
        noun: &str,
        ctx: Ctx,
        shape: &str,
    ) -> Option<Expr> {
        let value = self.resolve(e, ctx)?;
        match degree(&value) {
            Deg::Poly(1, 1) => Some(value),
            Deg::Zero | Deg::Poly(0, 0) => {
                self.err(
                    Diagnostic::error(
                        codes::NO_VELOCITY,
                        format!("the {noun} names no velocity"),
                        e.span,
                    )
                    .with_label("no frame velocity in here")
                    .with_help(&format!("{shape} {}", self.frame_list())),
                );
                None
            }
            _ => {
                let (span, label) = offending_term(e, &value, 1);
                self.err(
                    Diagnostic::error(
                        codes::NOT_LINEAR,
                        format!("the {noun} is not linear in the frame velocities"),
                        span,
                    )
                    .with_label(&label)
                    .with_help(
                        "every term must be one velocity times a function of the configuration",
                    ),
                );
                None
            }
        }
    }
}

/// The first top-level term (of the sum as written) whose velocity degree is not `want`, and a
/// label saying what is wrong with it.
pub(super) fn offending_term(e: &ast::Expr, value: &Expr, want: u32) -> (Span, String) {
    let mut terms = Vec::new();
    collect_terms(e, value, &mut terms);
    for (ast_term, term) in &terms {
        let label = match degree(term) {
            Deg::Zero => continue,
            Deg::Poly(a, b) if a == want && b == want => continue,
            Deg::Poly(a, b) if a == b => {
                format!("this term has degree {a} in the velocities, not {want}")
            }
            Deg::Poly(a, b) => format!("this term mixes degrees {a} to {b} in the velocities"),
            Deg::NonPoly(why) => format!("{why}: not polynomial in the velocities"),
        };
        return (ast_term.span, label);
    }
    (e.span, format!("not of degree {want} in the velocities"))
}

pub(super) fn collect_terms<'a>(
    e: &'a ast::Expr,
    value: &'a Expr,
    out: &mut Vec<(&'a ast::Expr, &'a Expr)>,
) {
    match (&e.kind, value) {
        (ExprKind::Binary(BinOp::Add | BinOp::Sub, a, b), Expr::Binary(_, va, vb)) => {
            collect_terms(a, va, out);
            collect_terms(b, vb, out);
        }
        (ExprKind::Neg(a), Expr::Neg(va)) => collect_terms(a, va, out),
        _ => out.push((e, value)),
    }
}

/// `"1 entry"`, `"3 entries"`.
pub(super) fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}
