//! Reference outputs of the generated standalone controllers for the Python package's tests:
//! runs `Controller::update` of the unicycle, the differential drive (actuator inputs) and the
//! spherical robot (a rotation factor) through sequences of random states and periods — with and
//! without the anti-windup limit, with a gain changed half-way — and writes every input and
//! output to `$CARGO_TARGET_TMPDIR/python/controller_vectors.json`.
//! `python/tests/test_controller.py` replays them through `nhpid.System.controller()` and
//! compares at 1e-12.

mod ctl {
    pub mod unicycle {
        nhpid::controller!("specs/unicycle.nhpid");
    }
    pub mod diffdrive {
        nhpid::controller!("specs/diffdrive.nhpid");
    }
    pub mod sphere {
        nhpid::controller!("specs/spherical_robot.nhpid");
    }
}

use serde_json::{Value, json};

/// Fixed pseudo-random numbers in [−1, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn array<const K: usize>(&mut self, scale: f64) -> [f64; K] {
        std::array::from_fn(|_| scale * self.next())
    }
}

const STEPS: usize = 40;

/// One controller's run: what `update` got and returned at each step (`OUT => U`: the
/// commands `U` of the output `OUT`).
macro_rules! sequence {
    ($ctl:expr, $rng:expr, $config:expr, $dim:literal, $z_limit:expr, $out:ident => $u:expr) => {{
        let mut c = $ctl;
        if let Some(l) = $z_limit {
            c = c.with_z_limit(l).expect("a positive z limit");
        }
        let mut steps = Vec::new();
        for k in 0..STEPS {
            if k == STEPS / 2 {
                c.set_param("kp", 15.0).unwrap();
            }
            let q = $config(&mut *$rng);
            let v = $rng.array::<$dim>(1.5);
            let dt = 0.0125 + 0.0075 * $rng.next();
            let $out = c.update(&q, &v, dt).unwrap();
            let u: Vec<f64> = $u;
            steps.push(json!({
                "q": q.to_vec(),
                "v": v.to_vec(),
                "dt": dt,
                "set_kp": if k == STEPS / 2 { Some(15.0) } else { None },
                "gamma": $out.gamma.to_vec(),
                "u": u,
                "z": c.z().to_vec(),
            }));
        }
        json!({ "z_limit": $z_limit, "steps": steps })
    }};
}

fn plane(rng: &mut Lcg) -> [f64; 3] {
    [2.0 * rng.next(), 2.0 * rng.next(), 3.0 * rng.next()]
}

fn sphere(rng: &mut Lcg) -> [f64; 11] {
    let r = nhpid::runtime::so3::rotvec(2.0 * rng.next(), 2.0 * rng.next(), 2.0 * rng.next());
    let mut q = [0.0; 11];
    nhpid::runtime::so3::write_row_major(&r, &mut q[..9]);
    q[9] = rng.next();
    q[10] = rng.next();
    q
}

#[test]
fn write_the_generated_controllers_outputs_on_random_states() {
    let mut rng = Lcg(2024);
    let mut specs = serde_json::Map::new();
    let mut runs = |name: &str, list: Vec<Value>| {
        specs.insert(name.to_string(), Value::Array(list));
    };
    let limits = [None, Some(0.05)];
    runs(
        "specs/unicycle.nhpid",
        limits
            .iter()
            .map(|l| {
                sequence!(ctl::unicycle::UnicycleController::default(), &mut rng, plane, 3, *l, _o => Vec::new())
            })
            .collect(),
    );
    runs(
        "specs/diffdrive.nhpid",
        limits
            .iter()
            .map(|l| {
                sequence!(ctl::diffdrive::DiffDriveController::default(), &mut rng, plane, 3, *l, o => o.u.to_vec())
            })
            .collect(),
    );
    runs(
        "specs/spherical_robot.nhpid",
        limits
            .iter()
            .map(|l| {
                sequence!(ctl::sphere::SphericalRobotController::default(), &mut rng, sphere, 5, *l, _o => Vec::new())
            })
            .collect(),
    );
    let doc = Value::Object(specs);
    // The limited runs must actually clamp, or the comparison would not test the clamp.
    let clamped = doc["specs/unicycle.nhpid"][1]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| {
            let z: Vec<f64> = serde_json::from_value(s["z"].clone()).unwrap();
            z.iter().map(|x| x * x).sum::<f64>().sqrt() > 0.049
        })
        .count();
    assert!(clamped > 0, "no step reached the anti-windup limit");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("python");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("controller_vectors.json");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    let back: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(back, doc, "the vectors round-trip through JSON exactly");
}
