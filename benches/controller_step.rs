//! One 1 ms controller step (two 0.5 ms RK4 substeps) plus the outputs, as a
//! 1 kHz co-simulation loop calls it. Goal (issue 11): ≤ 0.5 µs on the 2-core
//! CI machine; `benches/callgrind.sh` gives its instruction count, the stable figure.

use criterion::{Criterion, criterion_group, criterion_main};
use quadruped_cpg::{Controller, Inputs, Params};
use std::hint::black_box;

fn step_1ms(c: &mut Criterion) {
    let mut ctl =
        Controller::new(Params::default(), Inputs::default()).expect("defaults are valid");
    // Leave the start-up behind, and keep a medium-value transition running.
    ctl.step(2.0).expect("step");
    let mut inputs = ctl.inputs().clone();
    inputs.target_rad[1] = 1.2;
    ctl.set_inputs(inputs).expect("valid");
    c.bench_function("controller step 1 ms + outputs", |b| {
        b.iter(|| {
            ctl.step(black_box(1e-3)).expect("step");
            black_box(ctl.outputs())
        })
    });
}

criterion_group!(benches, step_1ms);
criterion_main!(benches);
