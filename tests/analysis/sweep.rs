//! `nhpid sweep` as a library: reproducible from the seed on any thread count, and shards merge
//! into exactly one run.

use nhpid::analysis::sweep::{Outcome, Shard, SweepOptions, SweepReport, merge, sweep};
use nhpid::analysis::{Domain, Probe};
use nhpid::runtime::System;

fn setup() -> (Probe, String) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid");
    let loaded = nhpid::load::model_from_path(path).expect("spec");
    (Probe::new(&loaded.model).expect("tapes"), loaded.source)
}

fn options(p: &Probe) -> SweepOptions {
    let mut o = SweepOptions::new(Domain::default_for(p.system().layout()), 12);
    o.t_end = 2.0;
    o.seed = 7;
    o.report_points = 11;
    o
}

fn run(threads: usize, shard: Option<Shard>) -> SweepReport {
    let (p, src) = setup();
    let o = options(&p);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| sweep(p, "unicycle", &src, &o, shard, None))
        .unwrap()
}

#[test]
fn same_json_on_one_and_two_threads() {
    let a = serde_json::to_string(&run(1, None)).unwrap();
    let b = serde_json::to_string(&run(2, None)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn merged_shards_equal_one_run() {
    let whole = run(2, None);
    assert_eq!(whole.summary.total, 12);
    assert_eq!(whole.summary.failed, 0);
    let parts: Vec<SweepReport> = (0..3)
        .map(|i| run(1, Some(Shard { index: i, count: 3 })))
        .map(|r| serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap())
        .collect();
    assert_eq!(parts[1].results.len(), 4);
    let merged = merge(parts.clone()).unwrap();
    assert_eq!(
        serde_json::to_string(&merged).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
    // Missing shards and foreign shards are refused.
    assert!(merge(parts[..2].to_vec()).is_err());
    let mut foreign = parts[2].clone();
    foreign.options.seed = 8;
    let err = merge(vec![parts[0].clone(), parts[1].clone(), foreign]).unwrap_err();
    assert!(err.to_string().contains("seed"), "{err}");
}

#[test]
fn outcomes_and_plot() {
    let r = run(2, None);
    assert!(
        r.results
            .iter()
            .all(|s| s.outcome != Outcome::Failed && s.w_monotone.is_some())
    );
    let svg = nhpid::analysis::sweep::svg(&r, 0, 1);
    assert!(svg.starts_with("<svg") && svg.matches("<circle").count() == 12 + 3);
}

#[test]
fn gain_box_and_velocity_box() {
    use nhpid::analysis::domain::Range;
    let (p, src) = setup();
    let layout = p.system().layout().clone();
    let vname = layout.frame_names()[2].to_string();
    let domain =
        Domain::with_ranges(&layout, &[(vname.clone(), Range::new(-1.0, 1.0))], true).unwrap();
    let mut o = SweepOptions::new(domain, 4);
    o.t_end = 1.0;
    o.report_points = 5;
    o.gain_box = vec![("kp".into(), Range::new(5.0, 40.0))];
    let r = sweep(p, "unicycle", &src, &o, None, None).unwrap();
    assert_eq!(r.dims.last(), Some(&vname));
    for s in &r.results {
        assert!(s.outcome != Outcome::Failed, "{:?}", s.error);
        assert!((5.0..=40.0).contains(&s.gains[0]));
        assert!((-1.0..=1.0).contains(&s.coords[3]));
    }
    // Velocities only with `velocities = true`.
    assert!(Domain::with_ranges(&layout, &[(vname, Range::new(-1.0, 1.0))], false).is_err());
}
