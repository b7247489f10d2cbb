//! `nhpid::system!` expands to the same code as the committed generated file: from a spec path
//! and from an inline spec.

mod from_macro {
    nhpid_macros::system!("specs/unicycle.nhpid");
}
mod from_file {
    #![allow(dead_code)]
    include!("../examples/generated/unicycle.rs");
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
