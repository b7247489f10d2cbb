//! One table of routes: the model's table, the spec language's `option projection` values and
//! docs/model.md's "Adding a route" list the same routes (the CLI's `--route` values are the
//! table's, tested in `src/cli/mod.rs`), and `auto` chooses the route it chose when it built
//! every candidate.

mod common;

use common::*;
use nhpid_model::RouteKind;

fn table() -> Vec<&'static str> {
    RouteKind::all().map(RouteKind::name).collect()
}

#[test]
fn the_spec_option_values_are_auto_and_the_table() {
    let info = nhpid_spec::vocab::option("projection").expect("the projection option");
    let mut expected = vec!["auto"];
    expected.extend(table());
    assert_eq!(info.values, &expected[..]);
    for r in RouteKind::all() {
        assert_eq!(
            RouteKind::requested(nhpid_spec::vocab::projection_route(r.name()).unwrap()),
            Some(r)
        );
    }
}

/// The rows of the table under "## Adding a route" in docs/model.md: `(name, file)`.
fn documented_routes() -> Vec<(String, String)> {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/model.md"))
        .unwrap();
    let section = doc
        .split("\n## Adding a route\n")
        .nth(1)
        .expect("docs/model.md has an \"Adding a route\" section");
    let section = section.split("\n## ").next().unwrap();
    section
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let name = cells.get(1)?.strip_prefix('`')?.strip_suffix('`')?;
            let file = cells.get(2)?.strip_prefix('`')?.strip_suffix('`')?;
            Some((name.to_string(), file.to_string()))
        })
        .collect()
}

#[test]
fn docs_list_the_table_with_one_file_per_route() {
    let docs = documented_routes();
    let names: Vec<&str> = docs.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, table(), "docs/model.md, \"Adding a route\"");
    for (name, file) in &docs {
        let path = format!("{}/../../{file}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(
            text.contains(&format!("RouteKind(\"{name}\")")),
            "{file} defines the `{name}` route"
        );
    }
}

#[test]
fn every_route_has_a_summary_and_a_code() {
    for r in RouteKind::all() {
        assert!(!r.summary().is_empty(), "{r:?}");
        assert!(r.unavailable_code().starts_with("E09"), "{r:?}");
        assert_eq!(r.name().parse::<RouteKind>(), Ok(r));
    }
}

/// The routes `auto` chose on every shipped spec and the N-trailer for N = 1…12 when it built
/// the right-hand side on every candidate (recorded with `nhpid check` before candidates were
/// bounded); choosing by lower bounds must not change one.
#[test]
fn auto_chooses_as_when_every_candidate_was_built() {
    let shipped = [
        ("chaplygin_sleigh.nhpid", "reduced"),
        ("diffdrive.nhpid", "closed"),
        ("diffdrive_wheels.nhpid", "nullspace"),
        ("knife_edge_incline.nhpid", "closed"),
        ("segway.nhpid", "reduced"),
        ("spherical_pendulum.nhpid", "nullspace"),
        ("spherical_robot.nhpid", "reduced"),
        ("spherical_robot_driven.nhpid", "reduced"),
        ("spherical_robot_se3.nhpid", "closed"),
        ("unicycle.nhpid", "closed"),
        ("unicycle_se2.nhpid", "reduced"),
        ("tracking/free_body.nhpid", "kkt"),
        ("tracking/sphere_line.nhpid", "reduced"),
        ("tracking/sphere_stop.nhpid", "reduced"),
        ("tracking/unicycle_circle.nhpid", "closed"),
        ("tracking/unicycle_se2_circle.nhpid", "reduced"),
        ("tracking/unicycle_se2_eight.nhpid", "reduced"),
        ("tracking/unicycle_se2_line.nhpid", "reduced"),
        ("tracking/unicycle_se2_stop.nhpid", "reduced"),
    ];
    for (spec, route) in shipped {
        let m = model(&load(spec), None);
        assert_eq!(m.route().name(), route, "{spec}: {:?}", m.route_costs());
    }
    let ntrailer = [
        "nullspace",
        "nullspace",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
        "recursive",
    ];
    for (n, route) in (1..=12).zip(ntrailer) {
        let m = model(&load_src(&nhpid_spec::ntrailer::spec(n)), None);
        assert_eq!(m.route().name(), route, "N = {n}: {:?}", m.route_costs());
    }
}

/// A route left out by its bound is still reported, with the bound as its estimate, and never
/// below the chosen route's estimate.
#[test]
fn unbuilt_candidates_are_reported_with_their_bound() {
    let m = model(&load_src(&nhpid_spec::ntrailer::spec(12)), None);
    let chosen = m
        .route_costs()
        .iter()
        .find(|c| c.route == m.route())
        .unwrap();
    assert!(chosen.built);
    let kkt = m
        .route_costs()
        .iter()
        .find(|c| c.route == RouteKind::KKT)
        .expect("kkt is always available");
    assert!(!kkt.built, "{:?}", m.route_costs());
    assert!(kkt.estimate > chosen.estimate);
}
