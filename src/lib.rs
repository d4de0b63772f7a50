//! Reference implementation of the Hopf-oscillator CPG with centre-of-gravity
//! adjustment of Wu, Shao and Wang, "Stable Quadruped Walking with the
//! Adjustment of the Center of Gravity".
//!
//! - [`controller`]: the paper's controller, sections II–III, as a plain library.
//! - [`frame`]: the one byte frame (magic, version, checksum) of every
//!   encoded state, with its writer and reader.
//! - `fmi2` (private): the thin FMI 2.0 co-simulation export layer of the
//!   `QuadrupedCpg` FMU, built as this crate's `cdylib`.

pub mod controller;
mod fmi2;
pub mod frame;

pub use controller::{Controller, Gait, Inputs, Joint, Leg, Outputs, Params};
