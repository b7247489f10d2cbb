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
            model(&sys, Some(RouteKind::RECURSIVE)),
            model(&sys, Some(RouteKind::REDUCED)),
        );
        assert_eq!(a.route(), RouteKind::RECURSIVE);
        assert_blocks_agree(&format!("{spec} recursive vs reduced"), &a, &b, 50, 1e-10);
    }
}

/// The shipped N = 12 trailer, where `auto` takes the recursive route: every block against the
/// reduced route's (fewer states: its tapes are long).
#[test]
fn the_twelve_trailer_takes_the_recursive_route_and_agrees_with_reduced() {
    let sys = load("ntrailer/ntrailer_12.nhpid");
    let (a, b) = (model(&sys, None), model(&sys, Some(RouteKind::REDUCED)));
    assert_eq!(a.route(), RouteKind::RECURSIVE, "{:?}", a.route_costs());
    assert_blocks_agree("N = 12 recursive vs reduced", &a, &b, 8, 1e-10);
}

/// A chain the trailers do not cover: a coefficient that depends on another body's angle
/// (`qx` reads `a`), a metric term that depends on the configuration (`J(1 + sin²b)/2`), a cross
/// term between two rates, a rate of a product, a `let` that uses velocities, an uncompensated
/// potential, and one constant-pivot row (`dy`) next to one that stays in the reduced system.
const CHAIN: &str = "system Chain {
    space x: R, y: R, a: S1, b: S1;
    param l = 0.7, m = 1.3, J = 0.2, g = 9.8;
    let px = x + l * cos(a);
    let py = y + l * sin(a);
    let qx = px + l * cos(b) * (1 + 0.1 * sin(a));
    let qy = py + l * sin(b);
    let r = px * qy;
    let spin = 0.5 * J * (1 + sin(b)^2) * db^2;
    kinetic 0.5 * m * (dot(px)^2 + dot(py)^2) + spin + 0.5 * m * (dot(qx)^2 + dot(qy)^2)
        + 0.1 * dot(px) * dot(qy) + 0.05 * dot(r)^2 + 0.5 * dx^2 + 0.1 * da^2;
    constraint dot(qx) * sin(b) - dot(qy) * cos(b);
    constraint dy - 0.5 * dot(px);
    potential m * g * 0.01 * qy;
    option compensate_potential = false;
    morse 0.5 * (x^2 + y^2) + (1 - cos(a)) + (1 - cos(b));
    gains kp = 4, kd = 2, ki = 0.3;
}";

#[test]
fn a_general_chain_of_lets_gives_the_matrix_routes_numbers() {
    let sys = load_src(CHAIN);
    let rec = model(&sys, Some(RouteKind::RECURSIVE));
    for other in [RouteKind::REDUCED, RouteKind::KKT] {
        let m = model(&sys, Some(other));
        assert_blocks_agree(
            &format!("chain recursive vs {other:?}"),
            &rec,
            &m,
            50,
            1e-10,
        );
    }
}

/// Forcing the route where it does not exist is E0917 at the system's name, with the reason.
#[test]
fn forcing_the_recursive_route_without_a_structure_is_an_error() {
    for (spec, why) in [
        ("unicycle.nhpid", "constant"),
        ("chaplygin_sleigh.nhpid", "`let`"),
        ("spherical_robot.nhpid", "`let`"),
        ("tracking/unicycle_circle.nhpid", "reference"),
    ] {
        let sys = load(spec);
        let err = nhpid_model::Model::new(
            &sys,
            &nhpid_model::ModelOptions {
                route: Some(RouteKind::RECURSIVE),
                ..Default::default()
            },
        )
        .err()
        .unwrap_or_else(|| panic!("{spec}: the recursive route should be unavailable"));
        assert_eq!(
            err[0].code,
            nhpid_spec::codes::RECURSIVE_ROUTE_UNAVAILABLE,
            "{spec}"
        );
        assert_eq!(err[0].primary, sys.name_span, "{spec}");
        let text = format!("{:?}", err[0]);
        assert!(text.contains(why), "{spec}: {text}");
    }
}

/// The closed loop's counted flops on the recursive route grow linearly in the number of
/// trailers: from N = 6 to 12 to 24 the increments are in the ratio 2 of the trailers added
/// (a quadratic cost gives 4; the reduced route's is near 4).
#[test]
fn the_recursive_right_hand_side_grows_linearly() {
    let flops = |n: usize, route: RouteKind| {
        let m = model(&load_src(&nhpid_spec::ntrailer::spec(n)), Some(route));
        m.route_costs()[0].program_flops as f64
    };
    let ratio = |route| {
        let (a, b, c) = (flops(6, route), flops(12, route), flops(24, route));
        (c - b) / (b - a)
    };
    let (rec, red) = (ratio(RouteKind::RECURSIVE), ratio(RouteKind::REDUCED));
    assert!(
        (1.8..2.3).contains(&rec),
        "recursive: increments ratio {rec}"
    );
    assert!(red > 3.0, "reduced: increments ratio {red}");
}

/// `auto` takes the recursive route from N = 3 trailers on; N = 1 and 2 keep the null-space
/// route, whose basis is cheaper for a chain that short.
#[test]
fn auto_takes_the_recursive_route_from_three_trailers_on() {
    for n in 1..=6 {
        let m = model(&load_src(&nhpid_spec::ntrailer::spec(n)), None);
        let want = if n >= 3 {
            RouteKind::RECURSIVE
        } else {
            RouteKind::NULL_SPACE
        };
        assert_eq!(m.route(), want, "N = {n}: {:?}", m.route_costs());
    }
}

/// `option projection = recursive;` in the spec language asks for the route.
#[test]
fn the_spec_option_asks_for_the_recursive_route() {
    let src = nhpid_spec::ntrailer::spec(2)
        .replace("    gains", "    option projection = recursive;\n    gains");
    assert!(src.contains("option projection = recursive;"));
    let m = model(&load_src(&src), None);
    assert_eq!(m.route(), RouteKind::RECURSIVE);
}
