//! The integrator flags of the commands that run many closed loops (`sweep`, `tune`): one
//! definition, the same defaults (coarser than `simulate`'s, for throughput).

use super::ranges;
use nhpid_runtime::Method;

#[derive(Debug, Clone, clap::Args)]
pub struct IntegratorArgs {
    /// Integrator (default: dopri5 on vector spaces, lie4 with a rotation factor).
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Step of the fixed-step methods.
    #[arg(long, default_value_t = 1e-2, value_parser = ranges::positive)]
    pub dt: f64,
    /// Relative tolerance of dopri5.
    #[arg(long, default_value_t = 1e-6, value_parser = ranges::positive)]
    pub rtol: f64,
    /// Absolute tolerance of dopri5.
    #[arg(long, default_value_t = 1e-9, value_parser = ranges::positive)]
    pub atol: f64,
}
