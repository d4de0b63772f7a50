//! The controller alone: a walk that crouches the front legs at t = 4 s,
//! printed as CSV (time, then per leg the hip and knee commands, x, z and the
//! hip amplitude in effect). `cargo run --release --example demo > demo.csv`
use quadruped_cpg::controller::joint_index;
use quadruped_cpg::{Controller, Inputs, Joint, Leg, Params};

fn main() {
    let mut c = Controller::new(Params::default(), Inputs::default()).expect("defaults are valid");
    let mut header = vec!["time".to_owned()];
    for leg in Leg::ALL {
        for s in ["hip.command", "knee.command", "x", "z", "amplitude"] {
            header.push(format!("{}.{s}", leg.name()));
        }
    }
    println!("{}", header.join(","));
    for k in 0..8000 {
        if k == 4000 {
            let mut inputs = c.inputs().clone();
            for leg in [Leg::LF, Leg::RF] {
                inputs.target_rad[joint_index(leg, Joint::Knee)] = 1.4;
                inputs.transition_time_s[joint_index(leg, Joint::Knee)] = 2.0;
            }
            c.set_inputs(inputs).expect("valid inputs");
        }
        c.step(1e-3).expect("step");
        if k % 20 == 19 {
            let o = c.outputs();
            let mut row = vec![format!("{:.3}", c.time_s())];
            for leg in Leg::ALL {
                let i = leg as usize;
                row.extend(
                    [
                        o.command_rad[joint_index(leg, Joint::Hip)],
                        o.command_rad[joint_index(leg, Joint::Knee)],
                        o.x[i],
                        o.z[i],
                        o.amplitude_rad[i],
                    ]
                    .map(|v| format!("{v:.5}")),
                );
            }
            println!("{}", row.join(","));
        }
    }
}
