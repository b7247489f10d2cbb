//! Phase 5, signature: the method's parameters, return type and doc comment.

use super::collect::callee_of;
use super::naming::Naming;
use super::{doc_lines, flops_text, param_name};
use crate::expr::ident;
use crate::target::Target;
use nhpid_model::{Block, InputGroup, Model, SolveCost};
use nhpid_sym::FlopCount;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The parameters of `block`'s method: one per input group that has a parameter, `_`-prefixed
/// when the body reads it not (groups a called block reads are passed on, so they count).
pub fn parameters(
    model: &Model,
    block: &Block,
    naming: &Naming,
    target: Target,
) -> Vec<TokenStream> {
    let mut used = naming.group_used.clone();
    for kind in block.callees() {
        for &g in &callee_of(model, kind).inputs {
            used.insert(g, true);
        }
    }
    let n = model.dim();
    let real = target.real();
    let array = |len: usize| {
        let l = Literal::usize_unsuffixed(len);
        quote!(&[#real; #l])
    };
    block
        .inputs
        .iter()
        .filter_map(|&g| {
            let name = param_name(g)?;
            let ty = match g {
                InputGroup::Config => array(model.syms().config.len()),
                InputGroup::Lyapunov => quote!(&LyapunovConstants),
                InputGroup::SamplePeriod | InputGroup::Time => quote!(#real),
                InputGroup::Actuators => array(model.syms().actuators.len()),
                _ => array(n),
            };
            let name = if used.get(&g).copied().unwrap_or(false) {
                ident(name)
            } else {
                ident(&format!("_{name}"))
            };
            Some(quote!(#name: #ty))
        })
        .collect()
}

/// The method's doc: the paper quantity, what it returns, what it costs, and its errors.
pub fn doc(
    model: &Model,
    block: &Block,
    flops: &FlopCount,
    solve: &SolveCost,
    fallible: bool,
    target: Target,
) -> TokenStream {
    let mut doc: Vec<String> = vec![block.kind.doc().to_string(), String::new()];
    let outs: Vec<String> = block
        .outputs
        .iter()
        .map(|o| format!("`{}` ({})", o.name, shape_text(o)))
        .collect();
    doc.push(if outs.len() == 1 {
        format!("Returns {}.", outs[0])
    } else {
        let names: Vec<&str> = block.outputs.iter().map(|o| o.name.as_str()).collect();
        format!("Returns `({})`: {}.", names.join(", "), outs.join(", "))
    });
    doc.push(String::new());
    if block.kind == nhpid_model::BlockKind::Rhs {
        doc.extend(crate::layout::slot_doc_lines(&model.system().slot_layout()));
        doc.push(String::new());
    }
    let mut cost = flops_text(flops, solve);
    for kind in block.callees() {
        let (p, q) = model.block_cost(callee_of(model, kind));
        cost.push_str(&format!("; calls `{}` ({} flops)", kind.name(), p + q));
    }
    doc.push(format!("Cost: {cost}."));
    if fallible {
        let error = target.error_name();
        doc.extend([
            String::new(),
            "# Errors".into(),
            String::new(),
            format!(
                "`{error}::Singular` when a factorised matrix is singular, \
                 `{error}::NonFinite` when a result is not finite."
            ),
        ]);
    }
    doc_lines(&doc)
}

/// The whole method from its parts.
pub fn method(
    block: &Block,
    docs: TokenStream,
    params: &[TokenStream],
    ty: TokenStream,
    fallible: bool,
    body: &[TokenStream],
    target: Target,
) -> TokenStream {
    let error = target.error();
    let ty = if fallible {
        quote!(Result<#ty, #error>)
    } else {
        ty
    };
    let method = ident(block.kind.name());
    // A helper serves the other methods only (its entries mean nothing on their own), and is
    // inlined into each: its callers evaluate the same sines and cosines, which the compiler
    // then computes once (called instead, the N = 3 trailer's `pid` took 1533 instructions
    // where the inline copy took 1043).
    let vis = if block.kind.is_helper() {
        quote!(#[inline(always)])
    } else {
        quote!(pub)
    };
    quote! {
        #docs
        #vis fn #method(&self, #(#params),*) -> #ty {
            #(#body)*
        }
    }
}

fn shape_text(o: &nhpid_model::Output) -> String {
    match (o.rows, o.cols) {
        _ if o.scalar => "scalar".into(),
        (r, 1) => format!("{r}-vector"),
        (r, c) => format!("{r}×{c}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::collect::Collected;
    use crate::block::tests::model;
    use crate::layout::SystemNames;
    use nhpid_model::BlockKind;

    fn params(spec: &str, kind: BlockKind) -> Vec<String> {
        let m = model(spec);
        let names = SystemNames::new(&m);
        let b = m.block(kind).unwrap();
        let c = Collected::new(&m, b, m.program(kind).unwrap().unwrap());
        let naming = Naming::new(&m, &names, b, &c);
        parameters(&m, b, &naming, Target::SIMULATION)
            .iter()
            .map(|p| p.to_string())
            .collect()
    }

    #[test]
    fn unread_parameters_are_underscored() {
        assert_eq!(params("unicycle", BlockKind::Metric), ["_q : & [f64 ; 3]"]);
        assert_eq!(params("unicycle", BlockKind::Morse), ["q : & [f64 ; 3]"]);
    }

    #[test]
    fn parameters_take_the_target_scalar() {
        let m = model("unicycle");
        let names = SystemNames::new(&m);
        let b = m.block(BlockKind::ControllerStep).unwrap();
        let c = Collected::new(&m, b, m.program(b.kind).unwrap().unwrap());
        let naming = Naming::new(&m, &names, b, &c);
        let single = Target::controller(crate::controller::Float::F32);
        let p: Vec<String> = parameters(&m, b, &naming, single)
            .iter()
            .map(|p| p.to_string())
            .collect();
        assert_eq!(p[0], "q : & [f32 ; 3]");
        assert_eq!(p.last().unwrap(), "h : f32");
    }

    #[test]
    fn groups_without_a_parameter_are_read_from_self() {
        // `rhs` reads the parameters, gains and disturbance, which are fields.
        assert_eq!(
            params("unicycle", BlockKind::Rhs),
            ["q : & [f64 ; 3]", "v : & [f64 ; 3]", "z : & [f64 ; 3]"]
        );
        let l = params("unicycle", BlockKind::Lyapunov);
        assert_eq!(l.last().unwrap(), "c : & LyapunovConstants");
    }

    #[test]
    fn docs_name_cost_and_errors() {
        let m = model("ntrailer/ntrailer_1");
        let b = m.block(BlockKind::LyapunovRate).unwrap();
        let p = m.program(b.kind).unwrap().unwrap();
        let d = doc(&m, b, &p.flops(), &b.solve_cost(), true, Target::SIMULATION).to_string();
        assert!(d.contains("Cost: "), "{d}");
        assert!(d.contains("`SystemError::Singular`"), "{d}");
        let single = Target::controller(crate::controller::Float::F32);
        let c = doc(&m, b, &p.flops(), &b.solve_cost(), true, single).to_string();
        assert!(
            c.contains("`ControlError::Singular`") && !c.contains("SystemError"),
            "{c}"
        );
        assert!(d.contains("calls `rhs` ("), "{d}");
        assert!(d.contains("# Errors"), "{d}");
        let d = doc(
            &m,
            m.block(BlockKind::Morse).unwrap(),
            &p.flops(),
            &b.solve_cost(),
            false,
            Target::SIMULATION,
        );
        assert!(!d.to_string().contains("# Errors"));
        assert!(d.to_string().contains("Returns `V` (scalar)."), "{d}");
    }
}
