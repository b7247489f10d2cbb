//! Generated geometric PID controllers in a `#![no_std]` crate, as firmware carries them.
//!
//! * [`diffdrive`]: the differential-drive robot with its two wheel torques as inputs, the file
//!   `nhpid generate specs/diffdrive.nhpid --controller` writes, committed as
//!   `examples/generated/diffdrive_controller.rs` and included here as a user drops it in.
//! * [`unicycle`]: the paper's unicycle (the control as a force covector), likewise.
//! * [`sphere`]: the spherical robot through the macro, `nhpid::controller!(…)`.
//! * [`sphere_f32`]: the same controller in single precision (`float = f32`).
//!
//! The crate has no `std`, no allocator and no panics on the controllers' paths; a loop calls
//! `update` once per sample:
//!
//! ```
//! use nhpid_firmware_example::diffdrive::DiffDriveController;
//! let mut ctl = DiffDriveController::default().with_limits([1.5, 1.5]).unwrap();
//! // Each sample (here 100 Hz): measured x, y, θ and their rates dx/dt, dy/dt, dθ/dt (world
//! // frame, `DiffDriveController::V_NAMES`) in, torques out (clipped to ±1.5 N·m).
//! let (q, v) = ([1.0, -0.1, 0.6], [0.0; 3]);
//! let out = ctl.update(&q, &v, 0.01).unwrap();
//! let [tau_r, tau_l] = out.u;
//! assert!(tau_r.abs() <= 1.5 && tau_l.abs() <= 1.5);
//! assert!(out.saturated[0], "the first command asks for more than 1.5 N·m");
//! ```

#![no_std]
#![warn(missing_docs)]

/// The differential-drive robot (wheel torques), from the committed generated file.
// The generated controllers' undocumented `ControlError` fields (`missing_docs`), tuple return
// types (`clippy::type_complexity`) and NaN-rejecting `!(x > 0.0)` checks
// (`clippy::neg_cmp_op_on_partial_ord`) are the emitter's to change (codegen/emit).
#[allow(
    missing_docs,
    clippy::type_complexity,
    clippy::neg_cmp_op_on_partial_ord
)]
pub mod diffdrive {
    include!("../../generated/diffdrive_controller.rs");
}

/// The paper's unicycle, from the committed generated file.
// The generated controllers' undocumented `ControlError` fields (`missing_docs`), tuple return
// types (`clippy::type_complexity`) and NaN-rejecting `!(x > 0.0)` checks
// (`clippy::neg_cmp_op_on_partial_ord`) are the emitter's to change (codegen/emit).
#[allow(
    missing_docs,
    clippy::type_complexity,
    clippy::neg_cmp_op_on_partial_ord
)]
pub mod unicycle {
    include!("../../generated/unicycle_controller.rs");
}

/// The spherical robot, through the macro.
// The same code as the included files, so the same lints (see above).
#[allow(
    missing_docs,
    clippy::type_complexity,
    clippy::neg_cmp_op_on_partial_ord
)]
pub mod sphere {
    nhpid::controller!("../../specs/spherical_robot.nhpid");
}

/// The spherical robot in single precision.
#[allow(
    missing_docs,
    clippy::type_complexity,
    clippy::neg_cmp_op_on_partial_ord
)]
pub mod sphere_f32 {
    nhpid::controller!("../../specs/spherical_robot.nhpid", float = f32);
}

/// Present only in the proof build (see `Cargo.toml`): a `std` in the graph makes this a
/// duplicate lang item.
#[cfg(feature = "prove-no-std")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
