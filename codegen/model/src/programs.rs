//! The straight-line program of each block, built at most once.
//!
//! Common-subexpression elimination ([`Program::new`]) is the expensive part of costing and of
//! emitting a block, and the same program serves both: the route choice builds the right-hand
//! side's program to cost it, the emitter prints it, and the cost of a called block (in a
//! method's doc) reads it again. [`Programs`] keeps one per block kind, filled on first use (or
//! seeded with the program the route choice already built), so each is built once per model.

use crate::model::block_symbols;
use crate::plan::{Block, BlockKind, Step};
use crate::symbols::StateSymbols;
use nhpid_sym::{Ctx, Id, Program, SymError};
use std::sync::OnceLock;

/// One lazily built program per block kind (thread-safe: the emitter prints blocks in parallel).
#[derive(Debug, Default)]
pub(crate) struct Programs {
    cells: Vec<(BlockKind, OnceLock<Result<Program, SymError>>)>,
}

impl Programs {
    /// Empty cells for `blocks`, the cell of a block whose program is in `seeds` already filled.
    pub(crate) fn new(blocks: &[Block], seeds: Vec<(BlockKind, Program)>) -> Programs {
        let mut cells: Vec<_> = blocks.iter().map(|b| (b.kind, OnceLock::new())).collect();
        for (kind, program) in seeds {
            if let Some((_, cell)) = cells.iter_mut().find(|(k, _)| *k == kind) {
                let _ = cell.set(Ok(program));
            }
        }
        Programs { cells }
    }

    /// The program of `block`, built on first use; `None` when `block` is not one of the blocks
    /// given to [`Programs::new`] (its kind has no cell).
    pub(crate) fn get(
        &self,
        ctx: &Ctx,
        syms: &StateSymbols,
        block: &Block,
    ) -> Option<Result<&Program, SymError>> {
        let (_, cell) = self.cells.iter().find(|(k, _)| *k == block.kind)?;
        Some(
            cell.get_or_init(|| block_program(ctx, syms, block))
                .as_ref()
                .map_err(Clone::clone),
        )
    }
}

/// The straight-line program of a block's compute steps and outputs: inputs are the block's
/// input groups then its auxiliary symbols in creation order ([`block_symbols`]), outputs the
/// compute steps' expressions in plan order then the block's outputs. The emitter relies on this
/// order (it maps each program input back to the step that defines it).
pub(crate) fn block_program(
    ctx: &Ctx,
    syms: &StateSymbols,
    block: &Block,
) -> Result<Program, SymError> {
    let inputs = block_symbols(syms, block);
    let mut outs: Vec<Id> = Vec::new();
    for s in &block.plan.steps {
        if let Step::Compute { exprs, .. } = s {
            outs.extend_from_slice(exprs);
        }
    }
    outs.extend(block.output_exprs());
    Program::new(ctx, &inputs, &outs)
}
