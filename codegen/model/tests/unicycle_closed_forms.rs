//! The unicycle's closed forms, exactly as the paper prints them (example section).

mod common;
use common::*;
use nhpid_model::{BlockKind, Model, RouteKind};
use nhpid_sym::{Id, SymbolKind};

struct Syms {
    x: Id,
    y: Id,
    s: Id,
    c: Id,
    dx: Id,
    dy: Id,
    dth: Id,
    m: Id,
    j: Id,
}

fn syms(model: &mut Model) -> Syms {
    let ctx = model.ctx_mut();
    let th = ctx.symbol("q:theta", SymbolKind::Angle);
    Syms {
        x: ctx.symbol("q:x", SymbolKind::Coordinate),
        y: ctx.symbol("q:y", SymbolKind::Coordinate),
        s: ctx.sin(th),
        c: ctx.cos(th),
        dx: ctx.symbol("v:dx", SymbolKind::Velocity),
        dy: ctx.symbol("v:dy", SymbolKind::Velocity),
        dth: ctx.symbol("v:dtheta", SymbolKind::Velocity),
        m: ctx.symbol("p:m", SymbolKind::Parameter),
        j: ctx.symbol("p:J", SymbolKind::Parameter),
    }
}

/// `got == want` exactly after simplification, with m = J = 1 (the paper's unit robot).
#[track_caller]
fn assert_exact(model: &mut Model, kind: BlockKind, output: &str, want: &[Id]) {
    let got = model
        .block(kind)
        .unwrap()
        .output(output)
        .unwrap()
        .exprs
        .clone();
    assert_eq!(got.len(), want.len());
    let ctx = model.ctx_mut();
    let m = ctx.symbol("p:m", SymbolKind::Parameter);
    let j = ctx.symbol("p:J", SymbolKind::Parameter);
    let one = ctx.one();
    for (k, (&g, &w)) in got.iter().zip(want).enumerate() {
        let g1 = ctx.substitute(g, &[(m, one), (j, one)]);
        let d = ctx.sub(g1, w);
        assert!(
            ctx.is_zero(d),
            "{output}[{k}]: got {} want {}",
            ctx.display(g1),
            ctx.display(w)
        );
    }
}

fn unicycle() -> Model {
    model(&load("unicycle.nhpid"), Some(RouteKind::CLOSED))
}

#[test]
fn auto_route_is_closed_for_the_unicycle() {
    let m = model(&load("unicycle.nhpid"), None);
    assert_eq!(m.route(), RouteKind::CLOSED, "costs: {:?}", m.route_costs());
}

#[test]
fn projection_onto_the_annihilator_is_the_papers_matrix() {
    let mut model = unicycle();
    let Syms { s, c, .. } = syms(&mut model);
    let ctx = model.ctx_mut();
    let z = ctx.zero();
    let ss = ctx.mul2(s, s);
    let sc = ctx.mul2(s, c);
    let msc = ctx.neg(sc);
    let cc = ctx.mul2(c, c);
    let want = [ss, msc, z, msc, cc, z, z, z, z];
    assert_exact(&mut model, BlockKind::Projections, "P_Dstar_perp", &want);
}

#[test]
fn projection_reads_like_the_paper_without_simplification() {
    // With the unit parameters substituted, the construction-time canonical form is already
    // the paper's `s*s`, `-s*c`, `c*c`: what the emitter prints.
    let model = unicycle();
    let perp = model
        .block(BlockKind::Projections)
        .unwrap()
        .output("P_Dstar_perp")
        .unwrap()
        .exprs
        .clone();
    let shown: Vec<String> = perp.iter().map(|&e| model.ctx().display(e)).collect();
    assert_eq!(shown[0], "sin(q:theta)^2", "{shown:?}");
    assert_eq!(shown[1], "-sin(q:theta)*cos(q:theta)", "{shown:?}");
    assert_eq!(shown[4], "cos(q:theta)^2", "{shown:?}");
    assert_eq!(shown[8], "0");
}

#[test]
fn covariant_derivative_of_the_projection_is_the_papers() {
    let mut model = unicycle();
    let Syms { s, c, dth, .. } = syms(&mut model);
    let ctx = model.ctx_mut();
    let z = ctx.zero();
    let two = ctx.int(2);
    let a = ctx.mul(&[two, dth, s, c]);
    let ss = ctx.mul2(s, s);
    let cc = ctx.mul2(c, c);
    let d = ctx.sub(ss, cc);
    let b = ctx.mul2(d, dth);
    let na = ctx.neg(a);
    let want = [a, b, z, b, na, z, z, z, z];
    assert_exact(
        &mut model,
        BlockKind::NablaProjection,
        "nabla_P_Dstar_perp",
        &want,
    );
}

#[test]
fn constraint_force_is_the_papers_for_zero_control() {
    let mut model = unicycle();
    let Syms {
        s, c, dx, dy, dth, ..
    } = syms(&mut model);
    // γ_λ = (−2θ̇ẋsc + θ̇ẏ(c² − s²), θ̇ẋ(c² − s²) + 2θ̇ẏsc, 0) at γ = 0.
    let gam: Vec<Id> = model.syms().covector.clone();
    let ctx = model.ctx_mut();
    let z = ctx.zero();
    let m2 = ctx.int(-2);
    let two = ctx.int(2);
    let ss = ctx.mul2(s, s);
    let cc = ctx.mul2(c, c);
    let d = ctx.sub(cc, ss);
    let t1 = ctx.mul(&[m2, dth, dx, s, c]);
    let t2 = ctx.mul(&[dth, dy, d]);
    let f0 = ctx.add2(t1, t2);
    let t3 = ctx.mul(&[dth, dx, d]);
    let t4 = ctx.mul(&[two, dth, dy, s, c]);
    let f1 = ctx.add2(t3, t4);
    let want = [f0, f1, z];
    let got = model
        .block(BlockKind::ConstraintForce)
        .unwrap()
        .output("paper")
        .unwrap()
        .exprs
        .clone();
    let ctx = model.ctx_mut();
    let one = ctx.one();
    let mut zeros: Vec<(Id, Id)> = gam.iter().map(|&g| (g, z)).collect();
    let (pm, pj) = (
        ctx.symbol("p:m", SymbolKind::Parameter),
        ctx.symbol("p:J", SymbolKind::Parameter),
    );
    zeros.extend([(pm, one), (pj, one)]);
    for (k, (&g, &w)) in got.iter().zip(&want).enumerate() {
        let g0 = ctx.substitute(g, &zeros);
        let diff = ctx.sub(g0, w);
        assert!(
            ctx.is_zero(diff),
            "γ_λ[{k}] = {} want {}",
            ctx.display(g0),
            ctx.display(w)
        );
    }
}

#[test]
fn projected_gradient_is_the_papers() {
    let mut model = unicycle();
    let Syms { x, y, s, c, .. } = syms(&mut model);
    let ctx = model.ctx_mut();
    let xc = ctx.mul2(x, c);
    let ys = ctx.mul2(y, s);
    let k = ctx.add2(xc, ys);
    let want = [ctx.mul2(k, c), ctx.mul2(k, s), s];
    assert_exact(
        &mut model,
        BlockKind::ProjectedGradient,
        "P_D_grad_V",
        &want,
    );
    // With a unit metric the cotangent residual P_D* dV is the same vector.
    assert_exact(
        &mut model,
        BlockKind::ProjectedGradient,
        "P_Dstar_dV",
        &want,
    );
}

#[test]
fn d_critical_set_is_the_line_x_zero_sin_theta_zero() {
    // P_D* dV = ((xc + ys)c, (xc + ys)s, s) vanishes iff sin θ = 0 and x cos θ = 0, i.e. x = 0.
    let mut model = unicycle();
    let Syms { x, .. } = syms(&mut model);
    let res = model
        .block(BlockKind::ProjectedGradient)
        .unwrap()
        .output("P_Dstar_dV")
        .unwrap()
        .exprs
        .clone();
    let ctx = model.ctx_mut();
    let th = ctx.symbol("q:theta", SymbolKind::Angle);
    let zero = ctx.zero();
    let pi = ctx.symbol("pi_placeholder", SymbolKind::Parameter);
    let _ = pi;
    // On x = 0, θ = 0: every component is zero for every y.
    for &r in &res {
        let r0 = ctx.substitute(r, &[(x, zero), (th, zero)]);
        assert!(ctx.is_zero(r0), "residual {} on the line", ctx.display(r0));
    }
    // Numerically on θ = π too, and not zero off the line.
    let ev = nhpid_model::Evaluator::new(&model).unwrap();
    let p = [1.0, 1.0];
    let on = eval(
        &ev,
        BlockKind::ProjectedGradient,
        &nhpid_model::BlockInputs {
            config: &[0.0, 0.7, std::f64::consts::PI],
            params: &p,
            ..Default::default()
        },
    );
    assert!(on.iter().all(|v| v.abs() < 1e-12), "{on:?}");
    for q in [[0.1, 0.0, 0.0], [0.0, 0.3, 0.2], [0.5, -0.2, 0.4]] {
        let off = eval(
            &ev,
            BlockKind::ProjectedGradient,
            &nhpid_model::BlockInputs {
                config: &q,
                params: &p,
                ..Default::default()
            },
        );
        assert!(off.iter().any(|v| v.abs() > 1e-3), "{q:?}: {off:?}");
    }
}

#[test]
fn metric_christoffel_and_rate_of_the_unicycle() {
    let mut model = unicycle();
    let Syms {
        s, c, dth, m, j, ..
    } = syms(&mut model);
    let g = model
        .block(BlockKind::Metric)
        .unwrap()
        .output("G")
        .unwrap()
        .exprs
        .clone();
    let ctx = model.ctx_mut();
    let z = ctx.zero();
    assert_eq!(g, vec![m, z, z, z, m, z, z, z, j]);
    let gam = model
        .block(BlockKind::Christoffel)
        .unwrap()
        .output("Gamma")
        .unwrap()
        .exprs
        .clone();
    assert!(gam.iter().all(|&e| e == z), "constant metric: Γ = 0");
    let rate = model
        .block(BlockKind::ConstraintRate)
        .unwrap()
        .output("XvA")
        .unwrap()
        .exprs
        .clone();
    let ctx = model.ctx_mut();
    let want = [ctx.mul2(c, dth), ctx.mul2(s, dth), z];
    for (k, (&g, &w)) in rate.iter().zip(&want).enumerate() {
        let d = ctx.sub(g, w);
        assert!(ctx.is_zero(d), "XvA[{k}] = {}", ctx.display(g));
    }
}
