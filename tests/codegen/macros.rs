//! `nhpid::system!` expands to the same code as the committed generated file: from a spec path
//! and from an inline spec.

mod from_macro {
    nhpid_macros::system!("specs/unicycle.nhpid");
}
mod from_file {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/unicycle.rs");
}
mod inline {
    nhpid_macros::system! {
        system Line {
            space x: R;
            metric diag(2);
            morse 0.5 * x^2;
            gains kp = 3, kd = 1, ki = 0;
        }
    }
}

/// No constraints and a non-diagonal metric: the KKT route with `m = 0` (empty `A`, `Ȧ`).
mod unconstrained {
    nhpid_macros::system! {
        system Coupled {
            space a: S1, b: S1;
            kinetic 0.5 * (da^2 + db^2) + 0.25 * cos(b) * da * db;
            morse (1 - cos(a)) + (1 - cos(b));
            gains kp = 2, kd = 1, ki = 0.5;
        }
    }
}

use nhpid::runtime::System;

#[test]
fn macro_and_file_agree() {
    let (a, b) = (
        from_macro::Unicycle::default(),
        from_file::Unicycle::default(),
    );
    let (q, v, z) = ([0.3, -0.2, 0.7], [0.1, 0.2, 0.3], [0.0; 3]);
    let (mut va, mut za, mut vb, mut zb) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    System::rhs(&a, &q, &v, &z, &mut va, &mut za).unwrap();
    System::rhs(&b, &q, &v, &z, &mut vb, &mut zb).unwrap();
    assert_eq!((va, za), (vb, zb));
    assert_eq!(a.params(), b.params());
}

#[test]
fn inline_spec() {
    let s = inline::Line::default().with_kp(4.0);
    assert_eq!(inline::Line::DIM, 1);
    let (vd, zd) = s.rhs(&[1.0], &[0.0], &[0.0]);
    assert_eq!((vd[0], zd[0]), (-2.0, 0.5));
}

#[test]
fn an_unconstrained_system_with_a_full_metric_generates_and_runs() {
    let s = unconstrained::Coupled::default();
    let (q, v, z) = ([0.4, -0.3], [0.2, 0.1], [0.05, 0.0]);
    let (mut vd, mut zd) = ([0.0; 2], [0.0; 2]);
    System::rhs(&s, &q, &v, &z, &mut vd, &mut zd).unwrap();
    assert!(vd.iter().chain(&zd).all(|x| x.is_finite()));
    // Without constraints D is everything: P_{D*⊥} = 0, so its covariant derivative and the
    // constraint force vanish.
    let nab = s.nabla_projection(&q, &v).unwrap();
    assert!(nab.amax() < 1e-12, "{nab}");
    let (paper, mult) = s.constraint_force(&q, &v, &[0.3, -0.7]).unwrap();
    assert!(
        paper.amax() < 1e-12 && mult.amax() < 1e-12,
        "{paper} {mult}"
    );
    let (_, p_dstar, perp) = s.projections(&q).unwrap();
    assert!(perp.amax() < 1e-12 && (p_dstar - nalgebra::Matrix2::identity()).amax() < 1e-12);
}
