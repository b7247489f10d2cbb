//! One table of routes: the model's table is the only list of route names (the spec language
//! takes any name for `option projection` and the model refuses an unknown one, located), and
//! docs/model.md's "Adding a route" lists the same routes (the CLI's `--route` values are the
//! table's, tested in `src/cli/mod.rs`); `auto` chooses the route it chose when it built every
//! candidate, and every route's lower bound is at most its built estimate.

mod common;

use common::*;
use nhpid_model::RouteKind;

fn table() -> Vec<&'static str> {
    RouteKind::all().map(RouteKind::name).collect()
}

/// The spec vocabulary names no route: `option projection` is `auto` or open, so adding a route
/// is its file and its table row.
#[test]
fn the_spec_vocabulary_lists_no_route() {
    let info = nhpid_spec::vocab::option("projection").expect("the projection option");
    assert_eq!(info.values, &["auto"]);
    assert!(info.open.is_some());
    let vocab = include_str!("../../spec/src/vocab.rs");
    for r in RouteKind::all() {
        assert!(
            !vocab.contains(&format!("\"{}\"", r.name())),
            "codegen/spec/src/vocab.rs names the `{}` route",
            r.name()
        );
    }
}

/// A misspelt route in the spec is the model's error, at the name, with the table's closest
/// route as the suggestion (the spec checker accepts any name there).
#[test]
fn a_misspelt_route_is_refused_at_its_name_with_a_suggestion() {
    let src = std::fs::read_to_string(spec_path("unicycle.nhpid"))
        .unwrap()
        .replace("    gains", "    option projection = nulspace;\n    gains");
    let system = load_src(&src);
    let Err(d) = nhpid_model::Model::new(&system, &Default::default()) else {
        panic!("`nulspace` is no route");
    };
    let text = nhpid_spec::render(&d, "u.nhpid", &src);
    let line = src
        .lines()
        .position(|l| l.contains("nulspace"))
        .expect("the edit")
        + 1;
    assert!(
        text.contains("error[E0205]: `nulspace` is not a projection route"),
        "{text}"
    );
    assert!(text.contains(&format!("--> u.nhpid:{line}:25")), "{text}");
    assert!(text.contains("^^^^^^^^ no route of this name"), "{text}");
    assert!(text.contains("help: did you mean `nullspace`?"), "{text}");
    for r in RouteKind::all() {
        assert!(text.contains(&format!("`{}`", r.name())), "{text}");
    }
    // `--route` does not hide the spec's error.
    let forced = nhpid_model::ModelOptions {
        route: Some(RouteKind::KKT),
        ..Default::default()
    };
    assert!(nhpid_model::Model::new(&system, &forced).is_err());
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

/// Every shipped spec (`specs/**/*.nhpid`) and the N-trailer for N = 1…12.
fn every_spec() -> Vec<(String, nhpid_spec::System)> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "nhpid") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(std::path::Path::new(&spec_path("")), &mut files);
    files.sort();
    let mut specs: Vec<(String, nhpid_spec::System)> = files
        .iter()
        .map(|p| {
            let src = std::fs::read_to_string(p).unwrap();
            (p.display().to_string(), load_src(&src))
        })
        .collect();
    for n in 1..=12 {
        specs.push((format!("N = {n}"), load_src(&nhpid_spec::ntrailer::spec(n))));
    }
    specs
}

/// A route's lower bound never exceeds the estimate of its built right-hand side (so leaving
/// out a route by its bound never changes the choice): every route forced on every shipped spec
/// and N-trailer, the right-hand side alone built.
#[test]
fn every_bound_is_at_most_the_built_estimate() {
    // A degenerate metric with a constant pivot: the reduced system is factorised numerically.
    let degenerate = load_src(
        "system Degenerate {
            space x: R, y: R, theta: S1;
            param m = 1, J = 0.1;
            metric diag(0, m, J);
            constraint dx + sin(theta) * dy;
            morse 0.5 * (x^2 + y^2) + (1 - cos(theta));
            gains kp = 4, kd = 2, ki = 0.3;
            initial x = 0.5, y = 0.2, theta = 0.3;
        }",
    );
    let mut specs = every_spec();
    specs.push(("degenerate metric".to_string(), degenerate));
    let mut bounded = Vec::new();
    for (name, system) in specs {
        for r in RouteKind::all() {
            let options = nhpid_model::ModelOptions {
                route: Some(r),
                blocks: nhpid_model::Blocks::Rhs,
                ..Default::default()
            };
            let Ok(m) = nhpid_model::Model::new(&system, &options) else {
                continue; // unavailable for this system
            };
            let c = m.route_costs()[0];
            assert!(c.built, "{name}, {}", r.name());
            assert!(c.bound <= c.estimate, "{name}, {}: {c:?}", r.name());
            if c.bound > 0 {
                bounded.push(r);
            }
        }
    }
    for r in [RouteKind::KKT, RouteKind::REDUCED] {
        assert!(
            bounded.contains(&r),
            "{} is tested where its bound is not zero",
            r.name()
        );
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
