//! Other back ends for an [`Evaluator`]'s tapes: the interpreter keeps the plan (factorisations,
//! solves, bound matrices, calls) and hands each straight-line tape to a kernel — native code
//! from a run-time compiler — that computes exactly what [`Tape::eval`] does.

use super::{Evaluator, Op};
use nhpid_sym::Tape;

/// Evaluates one tape: reads `inputs[..tape.input_len()]`, writes
/// `outputs[..tape.output_len()]`, with the same values as [`Tape::eval`].
pub trait TapeKernel: Send + Sync {
    /// Evaluates into `outputs`.
    fn eval(&self, inputs: &[f64], outputs: &mut [f64]);
}

impl Evaluator {
    /// Every tape of every block, in a fixed order (block by block, its compute steps then its
    /// outputs): the order [`Evaluator::set_kernels`] expects.
    pub fn tapes(&self) -> Vec<&Tape> {
        let mut all = Vec::new();
        for b in &self.blocks {
            for op in &b.ops {
                if let Op::Tape { tape, .. } = op {
                    all.push(tape);
                }
            }
            all.push(&b.outputs);
        }
        all
    }

    /// Evaluate the tapes through `kernels`, one per entry of [`Evaluator::tapes`] in that order.
    /// Returns `false` (and changes nothing) when the count does not match.
    pub fn set_kernels(&mut self, kernels: Vec<Box<dyn TapeKernel>>) -> bool {
        if kernels.len() != self.tapes().len() {
            return false;
        }
        let mut kernels = kernels.into_iter();
        for b in &mut self.blocks {
            for op in &mut b.ops {
                if let Op::Tape { kernel, .. } = op {
                    *kernel = kernels.next();
                }
            }
            b.outputs_kernel = kernels.next();
        }
        true
    }

    /// Whether the tapes run as kernels ([`Evaluator::set_kernels`]) rather than interpreted.
    pub fn has_kernels(&self) -> bool {
        self.blocks.iter().any(|b| b.outputs_kernel.is_some())
    }
}
