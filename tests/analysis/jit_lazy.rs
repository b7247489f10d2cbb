//! The JIT compiles a block only when it is used (after `hot_after` interpreted evaluations),
//! once however many threads evaluate it, and a block compiled late gives the interpreter's
//! bits before and after the switch.

use nhpid::interp::{Backend, JitOptions, TapeSystem, initial_state};
use nhpid_model::{
    BlockInputs, BlockKernel, BlockKind, BlockView, EvalError, Evaluator, KernelCompiler, Model,
};
use nhpid_runtime::System;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

fn model(spec: &str) -> Model {
    nhpid::load::model_from_path(Path::new(env!("CARGO_MANIFEST_DIR")).join(spec))
        .unwrap_or_else(|e| panic!("{spec}: {e}"))
        .model
}

fn jit(hot_after: u32) -> JitOptions {
    JitOptions {
        hot_after: Some(hot_after),
        ..JitOptions::default()
    }
}

/// `kind` and every block it calls, transitively.
fn with_callees(m: &Model, kind: BlockKind) -> Vec<BlockKind> {
    let mut all = vec![kind];
    let mut i = 0;
    while i < all.len() {
        for c in m.block(all[i]).map(|b| b.callees()).unwrap_or_default() {
            if !all.contains(&c) {
                all.push(c);
            }
        }
        i += 1;
    }
    all
}

fn rhs(s: &TapeSystem, q: &[f64], v: &[f64], z: &[f64]) -> Vec<u64> {
    let n = v.len();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    s.rhs(q, v, z, &mut vd, &mut zd).expect("rhs");
    vd.iter().chain(&zd).map(|x| x.to_bits()).collect()
}

#[test]
fn a_block_not_called_is_not_compiled() {
    for spec in ["specs/unicycle.nhpid", "specs/spherical_robot.nhpid"] {
        let m = model(spec);
        let x = initial_state(m.system());
        let s = TapeSystem::with_jit(&m, jit(0)).unwrap();
        assert_eq!(s.backend(), Backend::Jit);
        assert!(s.evaluator().compiled_blocks().is_empty(), "{spec}");
        rhs(&s, &x.q, &x.v, &x.z);
        let compiled = s.evaluator().compiled_blocks();
        let reachable = with_callees(&m, BlockKind::Rhs);
        assert!(compiled.contains(&BlockKind::Rhs), "{spec}: {compiled:?}");
        assert!(
            compiled.iter().all(|k| reachable.contains(k)),
            "{spec}: compiled {compiled:?}, rhs reaches only {reachable:?}"
        );
        assert!(
            !compiled.contains(&BlockKind::Observe) && !compiled.contains(&BlockKind::Lyapunov),
            "{spec}: {compiled:?}"
        );
        s.observe(&x.q, &x.v, &x.z).expect("observe");
        assert!(
            s.evaluator()
                .compiled_blocks()
                .contains(&BlockKind::Observe),
            "{spec}"
        );
    }
}

#[test]
fn a_block_compiled_late_gives_the_interpreters_bits_before_and_after() {
    for spec in ["specs/unicycle.nhpid", "specs/spherical_robot.nhpid"] {
        let m = model(spec);
        let x = initial_state(m.system());
        let late = TapeSystem::with_jit(&m, jit(3)).unwrap();
        let reference = TapeSystem::with_backend(&m, Backend::Interpreter).unwrap();
        for call in 0..8 {
            let v: Vec<f64> = x.v.iter().map(|a| a + 0.1 * call as f64).collect();
            let z: Vec<f64> = x.z.iter().map(|a| a - 0.05 * call as f64).collect();
            assert_eq!(
                rhs(&late, &x.q, &v, &z),
                rhs(&reference, &x.q, &v, &z),
                "{spec}: call {call}"
            );
            let compiled = late.evaluator().compiled_blocks().contains(&BlockKind::Rhs);
            assert_eq!(compiled, call >= 3, "{spec}: after call {call}");
        }
        assert!(reference.evaluator().compiled_blocks().is_empty());
    }
}

/// Counts compiles and compiles with the JIT.
struct Counting {
    compiles: AtomicUsize,
    jit: nhpid_jit::Compiler,
}

struct Native(nhpid_jit::BlockCode);

impl BlockKernel for Native {
    fn eval(&self, inputs: &BlockInputs, outputs: &mut [f64]) -> Result<(), EvalError> {
        self.0.eval_inputs(inputs, outputs)
    }
}

impl KernelCompiler for Counting {
    fn compile(&self, block: &BlockView) -> Option<Arc<dyn BlockKernel>> {
        self.compiles.fetch_add(1, Ordering::SeqCst);
        Some(Arc::new(Native(self.jit.compile_block(block).ok()?)))
    }

    fn hot_after(&self, _: &BlockView) -> u32 {
        5
    }
}

/// A compiler that refuses: the block stays interpreted and is not retried.
struct Refusing(AtomicUsize);

impl KernelCompiler for Refusing {
    fn compile(&self, _: &BlockView) -> Option<Arc<dyn BlockKernel>> {
        self.0.fetch_add(1, Ordering::SeqCst);
        None
    }

    fn hot_after(&self, _: &BlockView) -> u32 {
        0
    }
}

#[test]
fn threads_sharing_an_evaluator_compile_each_block_once() {
    let m = model("specs/unicycle.nhpid");
    let x = initial_state(m.system());
    let mut eval = Evaluator::new(&m).unwrap();
    let counting = Arc::new(Counting {
        compiles: AtomicUsize::new(0),
        jit: nhpid_jit::Compiler::new(nhpid_jit::Settings::default()).unwrap(),
    });
    eval.set_compiler(counting.clone());
    let eval = Arc::new(eval);
    let params: Vec<f64> = m
        .system()
        .params
        .iter()
        .map(|p| p.default.to_f64())
        .collect();
    let gains = [1.0, 2.0, 0.5];
    let n = x.v.len();
    let disturbance = vec![0.0; n];
    std::thread::scope(|scope| {
        for _ in 0..4 {
            scope.spawn(|| {
                let mut ws = eval.workspace();
                let mut out = vec![0.0; eval.output_len(BlockKind::Morse).unwrap()];
                let inputs = nhpid_model::BlockInputs {
                    config: &x.q,
                    velocity: &x.v,
                    integral: &x.z,
                    params: &params,
                    gains: &gains,
                    disturbance: &disturbance,
                    ..Default::default()
                };
                for _ in 0..50 {
                    eval.eval(BlockKind::Morse, &inputs, &mut ws, &mut out)
                        .unwrap();
                }
            });
        }
    });
    assert_eq!(eval.compiled_blocks(), vec![BlockKind::Morse]);
    assert_eq!(counting.compiles.load(Ordering::SeqCst), 1);
    let interpreter = Evaluator::new(&m).unwrap();
    let inputs = nhpid_model::BlockInputs {
        config: &x.q,
        params: &params,
        ..Default::default()
    };
    let len = eval.output_len(BlockKind::Morse).unwrap();
    let (mut native, mut interpreted) = (vec![0.0; len], vec![0.0; len]);
    eval.eval(
        BlockKind::Morse,
        &inputs,
        &mut eval.workspace(),
        &mut native,
    )
    .unwrap();
    interpreter
        .eval(
            BlockKind::Morse,
            &inputs,
            &mut interpreter.workspace(),
            &mut interpreted,
        )
        .unwrap();
    assert_eq!(native[0].to_bits(), interpreted[0].to_bits());
    assert!(eval.block_view(BlockKind::Morse).is_some());
    assert!(eval.block_view(BlockKind::Reference).is_none());

    let mut refused = Evaluator::new(&m).unwrap();
    let refusing = Arc::new(Refusing(AtomicUsize::new(0)));
    refused.set_compiler(refusing.clone());
    let mut ws = refused.workspace();
    let mut out = vec![0.0; refused.output_len(BlockKind::Morse).unwrap()];
    let inputs = nhpid_model::BlockInputs {
        config: &x.q,
        params: &params,
        ..Default::default()
    };
    for _ in 0..3 {
        refused
            .eval(BlockKind::Morse, &inputs, &mut ws, &mut out)
            .unwrap();
    }
    assert!(refused.compiled_blocks().is_empty());
    assert!(refused.compiled_kernel(BlockKind::Morse).is_none());
    assert_eq!(
        refusing.0.load(Ordering::SeqCst),
        1,
        "retried a refused block"
    );
}

#[test]
fn by_default_a_block_compiles_after_its_own_break_even_count() {
    let (u, s) = (
        model("specs/unicycle.nhpid"),
        model("specs/spherical_robot.nhpid"),
    );
    let systems = [&u, &s].map(|m| TapeSystem::with_backend(m, Backend::Jit).unwrap());
    let threshold = |t: &TapeSystem| t.evaluator().hot_after(BlockKind::Rhs).unwrap();
    for t in &systems {
        let view = t.evaluator().block_view(BlockKind::Rhs).unwrap();
        assert_eq!(threshold(t), nhpid_jit::hot_after(&view));
        assert!(threshold(t) >= nhpid_jit::MIN_CALLS);
    }
    let ops =
        |t: &TapeSystem| nhpid_jit::block_ops(&t.evaluator().block_view(BlockKind::Rhs).unwrap());
    // The sphere's rhs is the larger block: it compiles sooner.
    assert!(ops(&systems[1]) > ops(&systems[0]));
    assert!(threshold(&systems[1]) < threshold(&systems[0]));
    let sphere = &systems[1];
    let x = initial_state(s.system());
    for _ in 0..threshold(sphere) {
        rhs(sphere, &x.q, &x.v, &x.z);
    }
    assert!(sphere.evaluator().compiled_blocks().is_empty());
    assert!(sphere.direct_blocks().is_empty());
    rhs(sphere, &x.q, &x.v, &x.z);
    assert_eq!(sphere.evaluator().compiled_blocks(), vec![BlockKind::Rhs]);
    assert_eq!(sphere.direct_blocks(), vec![BlockKind::Rhs]);
    let interp = TapeSystem::with_backend(&s, Backend::Interpreter).unwrap();
    assert_eq!(
        rhs(sphere, &x.q, &x.v, &x.z),
        rhs(&interp, &x.q, &x.v, &x.z)
    );
}
