//! The recursive route (`G`, `A`, `Γ`, `X_v A` through the rates of the spec's `let`s) against
//! the matrix routes, its availability, and its growth on the N-trailer.

mod common;
use common::*;
use nhpid_model::RouteKind;

#[test]
fn recursive_and_reduced_routes_give_the_same_numbers() {
    for spec in [
        "ntrailer/ntrailer_1.nhpid",
        "ntrailer/ntrailer_3.nhpid",
        "ntrailer/ntrailer_5.nhpid",
    ] {
        let sys = load(spec);
        let (a, b) = (
            model(&sys, Some(RouteKind::Recursive)),
            model(&sys, Some(RouteKind::Reduced)),
        );
        assert_eq!(a.route(), RouteKind::Recursive);
        assert_blocks_agree(&format!("{spec} recursive vs reduced"), &a, &b, 50, 1e-10);
    }
}
