//! The controller step of `benches/controller_step.rs` (one 1 ms step, two
//! 0.5 ms RK4 substeps, plus the outputs) repeated `N` times (first argument,
//! default 1000), for instruction counts under callgrind, which are stable on
//! a shared, noisy machine where timings are not. `benches/callgrind.sh` runs
//! it for two values of `N` and divides the difference of the totals by the
//! difference of the counts: the set-up cancels out.
//!
//! Uses only the API that commit c9ab64f already had, so that the script can
//! build this same file against that commit and give the ratio in one run.
use quadruped_cpg::{Controller, Inputs, Params};
use std::hint::black_box;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(1000, |a| a.parse().expect("N: a number of steps"));
    let mut ctl =
        Controller::new(Params::default(), Inputs::default()).expect("defaults are valid");
    // As the criterion bench: past the start-up, a medium-value transition running.
    ctl.step(2.0).expect("step");
    let mut inputs = ctl.inputs().clone();
    inputs.target_rad[1] = 1.2;
    ctl.set_inputs(inputs).expect("valid");
    for _ in 0..n {
        ctl.step(black_box(1e-3)).expect("step");
        black_box(ctl.outputs());
    }
}
