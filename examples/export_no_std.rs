//! The Rust modules `xytable export --lang rust` writes are `no_std`: this library example,
//! which `cargo test` builds, compiles the generated modules of `tests/fixtures/export/` in
//! a `#![no_std]` crate (`core` only, no allocator).
#![no_std]

/// The x axis' iteration-1 controller of the default XY-table, with its first loop.
#[rustfmt::skip]
#[path = "../tests/fixtures/export/kx.rs"]
pub mod kx;

/// The y axis' first loop alone.
#[rustfmt::skip]
#[path = "../tests/fixtures/export/first_y.rs"]
pub mod first_y;

/// One sample of the x law from rest at 0, a use of the module's API without `std`.
pub fn first_force(r: f64, x_m: f64) -> f64 {
    let mut law = kx::Kx::new();
    law.reset(&[0.0, 0.0]);
    let mut force = [0.0];
    law.step(&[r, x_m], &mut force);
    force[0]
}
