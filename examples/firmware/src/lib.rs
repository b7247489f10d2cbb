//! Generated geometric PID controllers in a `#![no_std]` crate, as firmware carries them.
//!
//! * [`unicycle`]: the file `nhpid generate specs/unicycle.nhpid --controller` writes, committed
//!   as `examples/generated/unicycle_controller.rs` and included here as a user drops it in.
//! * [`sphere`]: the spherical robot through the macro, `nhpid::controller!(…)`.
//! * [`sphere_f32`]: the same controller in single precision (`float = f32`).
//!
//! The crate has no `std`, no allocator and no panics on the controllers' paths; a loop calls
//! `update` once per sample:
//!
//! ```
//! use nhpid_firmware_example::unicycle::UnicycleController;
//! let mut ctl = UnicycleController::default();
//! let (q, v) = ([1.0, -0.1, 0.6], [0.0; 3]);
//! let out = ctl.update(&q, &v, 0.01).unwrap();
//! assert!(out.gamma.iter().all(|g| g.is_finite()));
//! ```

#![no_std]

/// The paper's unicycle, from the committed generated file.
pub mod unicycle {
    include!("../../generated/unicycle_controller.rs");
}

/// The spherical robot, through the macro.
pub mod sphere {
    nhpid::controller!("../../specs/spherical_robot.nhpid");
}

/// The spherical robot in single precision.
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
