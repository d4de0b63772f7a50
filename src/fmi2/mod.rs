//! The FMI 2.0 co-simulation export layer of the `QuadrupedCpg` FMU: a thin
//! shell around [`crate::controller`], built into this crate's `cdylib`.
//!
//! As in the Modelica Association's Reference FMUs, the FMI plumbing is
//! written once and kept apart from the model:
//!
//! - [`exports`]: the C functions of the FMI 2.0 common and co-simulation
//!   interfaces, type-checked against the standard's header, with null
//!   pointer checks and `catch_unwind` at the boundary.
//! - [`instance`]: one instance: the state machine, value references,
//!   statuses, the FMU's time.
//! - [`logging`]: the importer's logger and the log categories.
//! - [`state`]: FMU states and their versioned serialization.
//! - [`model`]: the model behind it: the controller and the values set.
//! - [`variables`]: the table of variables, the single source of truth from
//!   which [`model_description`] generates `modelDescription.xml` (a test
//!   checks the committed file is exactly the generated one).
//!
//! Contract: `../shared/DESIGN.md`, "The FMU contract"; semantics that the
//! standard leaves open are documented where they are implemented and in
//! the FMU's `documentation/index.html` (written by `fmu/package.py`).

mod exports;
mod instance;
mod logging;
mod model;
mod model_description;
mod state;
mod variables;
