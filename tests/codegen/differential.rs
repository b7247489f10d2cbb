//! The generated code against the model's tape evaluation: for each committed generated file,
//! random admissible states (velocity and integral error projected onto D), every block agrees
//! with `nhpid_model::Evaluator` to 1e-12 relative, and the `System` impl's `rhs` agrees with
//! the inherent method.

mod unicycle {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/unicycle.rs");
}
mod diffdrive {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/diffdrive.rs");
}
mod spherical_robot {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/spherical_robot.rs");
}
mod ntrailer_1 {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/ntrailer_1.rs");
}
mod ntrailer_3 {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/ntrailer_3.rs");
}

use nhpid::runtime::nalgebra::{SMatrix, SVector};
use nhpid::runtime::{LyapunovConstants, System};
use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model, ModelOptions};

const STATES: usize = 1000;
const TOL: f64 = 1e-12;

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

fn model(spec: &str) -> Model {
    let path = format!("{}/{spec}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(path).expect("spec");
    let checked = nhpid_spec::load(&src).expect("shipped spec");
    Model::new(&checked.system, &ModelOptions::default()).expect("model")
}

fn config(m: &Model, rng: &mut Lcg) -> Vec<f64> {
    let mut q = Vec::new();
    for f in &m.system().factors {
        match f.kind {
            nhpid_spec::FactorKind::SO3 => {
                let r = nhpid_spec::rotvec([2.0 * rng.next(), 2.0 * rng.next(), 2.0 * rng.next()]);
                q.extend(r.iter().flatten());
            }
            _ => q.push(2.0 * rng.next()),
        }
    }
    q
}

#[track_caller]
fn close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= TOL * scale,
            "{what}[{i}]: generated {g:e}, tape {w:e} (scale {scale:e})"
        );
    }
}

/// The state-independent inputs of the tape, taken from a generated system's parameters.
struct Fixed {
    params: Vec<f64>,
    gains: Vec<f64>,
    disturbance: Vec<f64>,
}

/// Generates the per-system test: `$m` is the module, `$ty` the struct, `$spec` the spec path.
macro_rules! differential {
    ($test:ident, $m:ident :: $ty:ident, $spec:literal, $states:expr) => {
        differential!(
            $test,
            $m::$ty,
            $spec,
            $states,
            |s: &$m::$ty, q, v, g, _u: &[f64]| ok(s.plant(q, v, g)).flat(),
            |_s: &$m::$ty, _q, _g| -> Option<Vec<f64>> { None }
        );
    };
    ($test:ident, $m:ident :: $ty:ident, $spec:literal, $states:expr, $plant:expr, $actuation:expr) => {
        #[test]
        fn $test() {
            let model = model($spec);
            let ev = Evaluator::new(&model).expect("tapes");
            let mut ws = ev.workspace();
            let mut eval = |kind: BlockKind, inp: &BlockInputs| -> Vec<f64> {
                let mut out = vec![0.0; ev.output_len(kind).expect("block")];
                ev.eval(kind, inp, &mut ws, &mut out).expect("tape eval");
                out
            };
            const N: usize = $m::$ty::DIM;
            const CL: usize = $m::$ty::CONFIG_LEN;
            let mut rng = Lcg(0x5eed_0000 + N as u64);
            // Non-default parameters, gains and disturbance, so every input is exercised.
            let mut sys = $m::$ty::default();
            let names: Vec<String> = sys.params().into_iter().map(|(n, _)| n).collect();
            for (n, v) in sys.params() {
                sys.set_param(&n, v * (1.0 + 0.1 * rng.next().abs()))
                    .unwrap();
            }
            for k in 0..N {
                sys.set_disturbance(k, 0.3 * rng.next());
            }
            let all: Vec<f64> = sys.params().into_iter().map(|(_, v)| v).collect();
            let np = names.len() - 3;
            let fixed = Fixed {
                params: all[..np].to_vec(),
                gains: all[np..].to_vec(),
                disturbance: sys.disturbance(),
            };
            let lc = LyapunovConstants {
                alpha: 0.3,
                beta: 0.2,
                gamma: 1.5,
                sigma: 0.1,
            };
            let lyap = [lc.alpha, lc.beta, lc.gamma, lc.sigma];
            for _ in 0..$states {
                let q: [f64; CL] = config(&model, &mut rng).try_into().unwrap();
                let base = BlockInputs {
                    config: &q,
                    params: &fixed.params,
                    gains: &fixed.gains,
                    disturbance: &fixed.disturbance,
                    lyapunov: &lyap,
                    ..Default::default()
                };
                // Admissible v and z: P_D applied to random vectors.
                let (p_d, _, _) = ok(sys.projections(&q));
                let v: [f64; N] = (p_d * SVector::<f64, N>::from_column_slice(&rng.vec(N))).into();
                let z: [f64; N] = (p_d * SVector::<f64, N>::from_column_slice(&rng.vec(N))).into();
                let gamma: [f64; N] = rng.vec(N).try_into().unwrap();
                let u = rng.vec(model.syms().actuators.len());
                let h = [0.01 * (1.0 + rng.next().abs())];
                let inp = BlockInputs {
                    velocity: &v,
                    integral: &z,
                    covector: &gamma,
                    actuators: &u,
                    sample_period: &h,
                    ..base
                };

                macro_rules! check {
                    ($kind:ident, $call:expr) => {
                        close(
                            stringify!($kind),
                            &ok($call).flat(),
                            &eval(BlockKind::$kind, &inp),
                        )
                    };
                }
                check!(Metric, sys.metric(&q));
                check!(Coriolis, sys.coriolis(&q, &v));
                check!(Constraints, sys.constraints(&q));
                check!(ConstraintRate, sys.constraint_rate(&q, &v));
                check!(MorseDifferential, sys.morse_differential(&q));
                check!(Projections, sys.projections(&q));
                check!(ProjectedGradient, sys.projected_gradient(&q));
                if ev.has_block(BlockKind::NablaProjection) {
                    check!(NablaProjection, sys.nabla_projection(&q, &v));
                }
                check!(ConstraintForce, sys.constraint_force(&q, &v, &gamma));
                check!(Pid, sys.pid(&q, &v, &z));
                check!(Integral, sys.integral(&q, &v, &z));
                check!(Rhs, sys.rhs(&q, &v, &z));
                check!(Energy, sys.energy(&q, &v));
                check!(Morse, sys.morse(&q));
                check!(Lyapunov, sys.lyapunov(&q, &v, &z, &lc));
                check!(LyapunovRate, sys.lyapunov_rate(&q, &v, &z, &lc));
                check!(Observe, sys.observe(&q, &v, &z));
                check!(ControllerStep, sys.controller_step(&q, &v, &z, h[0]));
                close(
                    "Plant",
                    &$plant(&sys, &q, &v, &gamma, &u),
                    &eval(BlockKind::Plant, &inp),
                );
                if let Some(got) = $actuation(&sys, &q, &gamma) {
                    close("Actuation", &got, &eval(BlockKind::Actuation, &inp));
                }
                let (vd, zd) = ok(sys.rhs(&q, &v, &z));
                // The trait impl against the direct call.
                let (mut vd2, mut zd2) = ([0.0; N], [0.0; N]);
                System::rhs(&sys, &q, &v, &z, &mut vd2, &mut zd2).unwrap();
                close(
                    "System::rhs",
                    &[vd2, zd2].concat(),
                    &[vd.as_slice(), zd.as_slice()].concat(),
                );
            }
        }
    };
}

/// Unwraps a generated method's result, fallible or not.
fn ok<T: Unwrap>(x: T) -> T::Out {
    x.unwrap_ok()
}

trait Unwrap {
    type Out;
    fn unwrap_ok(self) -> Self::Out;
}

impl<T, E: std::fmt::Debug> Unwrap for Result<T, E> {
    type Out = T;
    fn unwrap_ok(self) -> T {
        self.expect("generated block")
    }
}

macro_rules! plain {
    ($($t:ty),*) => {$(
        impl Unwrap for $t {
            type Out = $t;
            fn unwrap_ok(self) -> $t {
                self
            }
        }
    )*};
}
plain!(f64);
impl<const R: usize, const C: usize> Unwrap for SMatrix<f64, R, C> {
    type Out = Self;
    fn unwrap_ok(self) -> Self {
        self
    }
}
impl<A, B> Unwrap for (A, B) {
    type Out = Self;
    fn unwrap_ok(self) -> Self {
        self
    }
}
impl<A, B, C> Unwrap for (A, B, C) {
    type Out = Self;
    fn unwrap_ok(self) -> Self {
        self
    }
}
impl<A, B, C, D, E> Unwrap for (A, B, C, D, E) {
    type Out = Self;
    fn unwrap_ok(self) -> Self {
        self
    }
}

/// Outputs flattened as the tape lays them out (matrices row-major, outputs in order).
trait Flat {
    fn flat(&self) -> Vec<f64>;
}

impl Flat for f64 {
    fn flat(&self) -> Vec<f64> {
        vec![*self]
    }
}
impl<const R: usize, const C: usize> Flat for SMatrix<f64, R, C> {
    fn flat(&self) -> Vec<f64> {
        (0..R)
            .flat_map(|i| (0..C).map(move |j| self[(i, j)]))
            .collect()
    }
}
impl<A: Flat, B: Flat> Flat for (A, B) {
    fn flat(&self) -> Vec<f64> {
        [self.0.flat(), self.1.flat()].concat()
    }
}
impl<A: Flat, B: Flat, C: Flat> Flat for (A, B, C) {
    fn flat(&self) -> Vec<f64> {
        [self.0.flat(), self.1.flat(), self.2.flat()].concat()
    }
}
impl<A: Flat, B: Flat, C: Flat, D: Flat, E: Flat> Flat for (A, B, C, D, E) {
    fn flat(&self) -> Vec<f64> {
        [
            self.0.flat(),
            self.1.flat(),
            self.2.flat(),
            self.3.flat(),
            self.4.flat(),
        ]
        .concat()
    }
}

differential!(
    unicycle_blocks_match_tapes,
    unicycle::Unicycle,
    "specs/unicycle.nhpid",
    STATES
);
differential!(
    diffdrive_blocks_match_tapes,
    diffdrive::DiffDrive,
    "specs/diffdrive.nhpid",
    STATES,
    |s: &diffdrive::DiffDrive, q, v, g, u: &[f64]| ok(s.plant(q, v, g, u.try_into().unwrap()))
        .flat(),
    |s: &diffdrive::DiffDrive, q, g| Some(ok(s.actuation(q, g)).flat())
);
differential!(
    sphere_blocks_match_tapes,
    spherical_robot::SphericalRobot,
    "specs/spherical_robot.nhpid",
    STATES
);
differential!(
    ntrailer_1_blocks_match_tapes,
    ntrailer_1::Ntrailer1,
    "specs/ntrailer/ntrailer_1.nhpid",
    STATES
);
differential!(
    ntrailer_3_blocks_match_tapes,
    ntrailer_3::Ntrailer3,
    "specs/ntrailer/ntrailer_3.nhpid",
    STATES
);
