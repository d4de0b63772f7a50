//! The controller's outputs against a trajectory written by an earlier build.
//!
//! `tests/data/reference_*.csv` were written by the code of commit 5a89eec
//! (the start of the controller-speed work of issue 11), before the faster
//! coupling math: `WRITE_REFERENCE_TRAJECTORY=1 cargo test --release --test
//! reference_trajectory` writes the files that are missing with the current
//! code. The faster math (the coupling rotations from cached (cos, sin) pairs
//! instead of one sin/cos per pair and substep) changes the outputs at the
//! rounding level only; these tests bound that change, where the hash of
//! `tests/state_compat.rs` can only say "identical" or "not". Two runs of
//! 5 s, sampled every 20 ms: the paper's CPG with the defaults, and every
//! switchable option on through three gait transitions with varying inputs.

use quadruped_cpg::{Controller, Gait, Inputs, Outputs, Params};

const H: f64 = 1e-3;
/// Steps per sample.
const EVERY: usize = 20;
const STEPS: usize = 5000;
/// Angles (commands, x, z, amplitudes), rad: rounding-level differences over
/// 5 s stay near 1e-13 rad; anything that is not rounding is far above this.
const ANGLE_TOLERANCE_RAD: f64 = 1e-9;
/// Command rates, rad/s (the rates are up to ~ω·A = 2 rad/s, and carry the
/// coupling's derivative).
const RATE_TOLERANCE_RAD_S: f64 = 1e-8;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The columns of a sample: 8 commands, 8 command rates, x, z and the
/// amplitude of the 4 legs.
fn columns() -> Vec<String> {
    let mut v = Vec::new();
    for what in ["command", "commandRate"] {
        for j in 0..8 {
            v.push(format!(
                "{}.{what}",
                quadruped_cpg::controller::joint_name(j)
            ));
        }
    }
    for what in ["x", "z", "amplitude"] {
        for leg in ["LF", "RF", "LH", "RH"] {
            v.push(format!("{leg}.{what}"));
        }
    }
    v
}

fn row(o: &Outputs) -> Vec<f64> {
    o.command_rad
        .iter()
        .chain(&o.command_rate_rad_s)
        .chain(&o.x)
        .chain(&o.z)
        .chain(&o.amplitude_rad)
        .copied()
        .collect()
}

/// Measured inputs that vary in time, as a closed loop would give them.
fn measure(k: usize, i: &mut Inputs) {
    let t = k as f64 * H;
    i.pitch_rad = 0.05 * (3.0 * t).sin();
    for j in 0..8 {
        i.joint_angle_rad[j] = 0.5 + 0.1 * (2.0 * t + j as f64).sin();
        i.joint_velocity_rad_s[j] = 0.2 * (2.0 * t + j as f64).cos();
    }
}

/// The paper's CPG with the defaults.
fn paper_run() -> Vec<Vec<f64>> {
    let mut c = Controller::new(Params::default(), Inputs::default()).expect("valid");
    let mut rows = Vec::new();
    for k in 0..STEPS {
        let mut i = c.inputs().clone();
        measure(k, &mut i);
        c.set_inputs(i).expect("valid");
        c.step(H).expect("step");
        if k % EVERY == EVERY - 1 {
            rows.push(row(&c.outputs()));
        }
    }
    rows
}

/// Every switchable option on, three gait transitions (walk → trot → bound →
/// walk), a knee transition, steering, roll and foot forces that come and go.
fn options_run() -> Vec<Vec<f64>> {
    let params = Params {
        contact_feedback: true,
        stance_height_compensation: true,
        swing_lift_scaling: true,
        constant_speed_sweep: true,
        levelling: true,
        touchdown_search: true,
        posture_pitch_compensation: true,
        ..Params::default()
    };
    let mut c = Controller::new(params, Inputs::default()).expect("valid");
    let mut rows = Vec::new();
    for k in 0..STEPS {
        let t = k as f64 * H;
        let mut i = c.inputs().clone();
        measure(k, &mut i);
        i.roll_rad = 0.03 * (1.3 * t).sin();
        i.steer = 0.1 * (0.7 * t).sin();
        // Forces on the legs in stance (z > 0) after the start-up, as a ground would.
        for (leg, f) in i.foot_force_n.iter_mut().enumerate() {
            *f = if t > 1.0 && c.state().network.q[leg].y > 0.0 {
                120.0
            } else {
                0.0
            };
        }
        match k {
            1500 => i.gait = Gait::Trot,
            2800 => i.gait = Gait::Bound,
            3600 => i.gait = Gait::Walk,
            2000 => {
                i.target_rad[1] = 1.2;
                i.target_rad[3] = 1.2;
            }
            _ => {}
        }
        c.set_inputs(i).expect("valid");
        c.step(H).expect("step");
        if k % EVERY == EVERY - 1 {
            rows.push(row(&c.outputs()));
        }
    }
    rows
}

fn to_csv(rows: &[Vec<f64>]) -> String {
    let mut s = columns().join(",");
    s.push('\n');
    for r in rows {
        // `{:e}` is the shortest form that reads back to the same bits.
        let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn from_csv(text: &str) -> Vec<Vec<f64>> {
    let mut lines = text.lines();
    assert_eq!(lines.next().expect("header"), columns().join(","));
    lines
        .map(|l| l.split(',').map(|c| c.parse().expect("number")).collect())
        .collect()
}

fn check(file: &str, current: fn() -> Vec<Vec<f64>>) {
    let path = data(file);
    let rows = current();
    if std::env::var_os("WRITE_REFERENCE_TRAJECTORY").is_some() && !path.exists() {
        std::fs::write(&path, to_csv(&rows)).expect("write fixture");
    }
    let reference = from_csv(&std::fs::read_to_string(&path).expect("fixture present"));
    assert_eq!(reference.len(), rows.len(), "sample count");
    let names = columns();
    let mut worst = (0.0_f64, String::new());
    for (k, (want, got)) in reference.iter().zip(&rows).enumerate() {
        for (c, (w, g)) in want.iter().zip(got).enumerate() {
            let tol = if names[c].ends_with("commandRate") {
                RATE_TOLERANCE_RAD_S
            } else {
                ANGLE_TOLERANCE_RAD
            };
            let d = (w - g).abs();
            assert!(
                d <= tol,
                "{file}: {} at sample {k} (t = {} s): {g} against {w} (|Δ| = {d:e} > {tol:e})",
                names[c],
                (k + 1) * EVERY
            );
            if d > worst.0 {
                worst = (d, format!("{} at sample {k}", names[c]));
            }
        }
    }
    println!("{file}: largest difference {:e} ({})", worst.0, worst.1);
}

#[test]
fn the_paper_cpg_follows_the_reference_trajectory() {
    check("reference_paper.csv", paper_run);
}

#[test]
fn every_option_and_gait_transitions_follow_the_reference_trajectory() {
    check("reference_options.csv", options_run);
}
