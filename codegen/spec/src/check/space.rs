//! The `space` item: factor declarations, their kinds (looked up in the factor table) and the names they bind.

use super::*;

impl Cx {
    pub(super) fn space(&mut self, decls: &[ast::FactorDecl]) {
        let mut offset = 0;
        for d in decls {
            let index = self.factors.len();
            let Some(kind) = factors::lookup(&d.kind.name) else {
                let keywords: Vec<&str> = factors::all().map(|f| f.keyword()).collect();
                let mut diag = Diagnostic::error(
                    codes::UNKNOWN_FACTOR,
                    format!("unknown factor kind `{}`", d.kind.name),
                    d.kind.span,
                )
                .with_label("not a factor kind")
                .with_note(&format!("the factor kinds are {}", keywords.join(", ")));
                if let Some(k) = closest(&d.kind.name, keywords.iter().copied()) {
                    diag = diag.with_help(&format!("did you mean `{k}`?"));
                }
                self.err(diag);
                // keep the name bound so later uses do not cascade into "unknown name"
                self.define(&d.name, Binding::Coord(index), "");
                continue;
            };
            let info = kind.desc();
            let velocities: Vec<Ident> = match (info.velocities(), &d.args) {
                (VelocityNames::Prefixed, None) => {
                    vec![Ident {
                        name: format!("d{}", d.name.name),
                        span: d.name.span,
                    }]
                }
                (VelocityNames::Listed(k), Some(args)) if args.len() == k => args.clone(),
                (VelocityNames::Prefixed, Some(_)) => {
                    self.err(
                        Diagnostic::error(
                            codes::FACTOR_ARITY,
                            format!("`{}` takes no velocity names", info.keyword()),
                            d.span,
                        )
                        .with_label(&format!(
                            "its velocity is named `d{}` automatically",
                            d.name.name
                        ))
                        .with_help(&format!("write `{}`", kind.example(&d.name.name))),
                    );
                    continue;
                }
                (VelocityNames::Listed(k), args) => {
                    let given = args.as_ref().map_or(0, Vec::len);
                    self.err(
                        Diagnostic::error(
                            codes::FACTOR_ARITY,
                            format!(
                                "`{}` needs {k} velocity names, {given} given",
                                info.keyword()
                            ),
                            d.span,
                        )
                        .with_label(&format!("expected {k} names in parentheses"))
                        .with_help(&format!("write e.g. `{}`", kind.example(&d.name.name))),
                    );
                    continue;
                }
            };
            let binding = match info.symbol() {
                SymbolKind::Scalar => Binding::Coord(index),
                SymbolKind::Matrix { dim } => Binding::Matrix {
                    factor: index,
                    dim,
                    kind,
                },
            };
            self.define(&d.name, binding, "");
            for (k, v) in velocities.iter().enumerate() {
                let label = if info.velocities() == VelocityNames::Prefixed {
                    format!(
                        "the velocity `{}` of `{}` is defined here",
                        v.name, d.name.name
                    )
                } else {
                    String::new()
                };
                self.define(v, Binding::Vel(offset + k), &label);
            }
            self.factors.push(Factor {
                name: d.name.name.clone(),
                kind,
                velocities: velocities.iter().map(|v| v.name.clone()).collect(),
                frame_offset: offset,
                span: d.span,
            });
            offset += velocities.len();
        }
    }
}
