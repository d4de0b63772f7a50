//! Bytes written by earlier builds still decode to the same state.
//!
//! `tests/data/*.hex` were written by the code of the commit that added them
//! (`WRITE_STATE_FIXTURES=1 cargo test --release --test state_compat` writes
//! the fixtures that are missing with the current code: when a format's
//! version is bumped, add a test with a new file name and keep the old ones). Each test rebuilds the same state
//! by the same deterministic procedure and checks that the decoded one is
//! equal to it and goes on bit for bit.

mod common;

use common::*;
use quadruped_cpg::{Controller, Gait, Inputs, Params};

const H: f64 = 1e-3;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn fixture(name: &str, current: impl FnOnce() -> Vec<u8>) -> Vec<u8> {
    // Only new fixtures are written: an existing one holds an older build's bytes.
    if std::env::var_os("WRITE_STATE_FIXTURES").is_some() && !data(name).exists() {
        std::fs::write(data(name), to_hex(&current())).expect("write fixture");
    }
    from_hex(&std::fs::read_to_string(data(name)).expect("fixture present"))
}

/// A controller with non-default parameters and inputs, 1.5 s into a walk,
/// 0.1 s into a gait blend to trot.
fn controller_procedure() -> Controller {
    let params = Params {
        mu: 0.03,
        coupling_gain: 1.5,
        pitch_filter_time_s: 0.1,
        ..Params::default()
    };
    let mut inputs = Inputs {
        steer: 0.1,
        pitch_rad: 0.02,
        ..Inputs::default()
    };
    inputs.target_rad[1] = 1.2;
    let mut c = Controller::new(params, inputs).expect("valid");
    for k in 0..1500 {
        if k == 1400 {
            let mut i = c.inputs().clone();
            i.gait = Gait::Trot;
            c.set_inputs(i).expect("valid");
        }
        c.step(H).expect("step");
    }
    c
}

/// A controller with the reflexes on and under way (format 4 has their state).
fn reflex_procedure() -> Controller {
    let params = Params {
        levelling: true,
        touchdown_search: true,
        posture_pitch_compensation: true,
        hip_half_width_m: 0.25,
        search_depth_m: 0.02,
        ..Params::default()
    };
    let mut inputs = Inputs {
        roll_rad: 0.03,
        foot_force_n: [0.0, 25.0, 0.0, 5.0],
        ..Inputs::default()
    };
    inputs.target_rad[1] = 1.2;
    let mut c = Controller::new(params, inputs).expect("valid");
    for k in 0..1300 {
        if k == 1000 {
            let mut i = c.inputs().clone();
            i.foot_force_n = [30.0, 0.0, 0.0, 0.0];
            c.set_inputs(i).expect("valid");
        }
        c.step(H).expect("step");
    }
    c
}

fn controller_state_decodes_to_the_same_state(file: &str, version: u16) {
    controller_state_of(file, version, controller_procedure);
}

/// Tolerance between a state written by an earlier build and the same
/// procedure run by this build, relative to max(1, |value|): the coupling
/// rotations from cached (cos, sin) pairs and the inlined atan2 (issue 11)
/// changed results at the rounding level, about 1e-14 (tests/reference_trajectory.rs bounds it over 5 s).
const REBUILT_TOLERANCE: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= REBUILT_TOLERANCE * a.abs().max(b.abs()).max(1.0)
}

fn all_close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| close(x, y))
}

/// The numbers of a controller's state, in a fixed order.
fn state_numbers(c: &Controller) -> Vec<f64> {
    let s = c.state();
    let n = &s.network;
    let mut v = vec![s.time_s, n.blend];
    v.extend(n.q.iter().flat_map(|q| [q.x, q.y]));
    v.extend(n.offsets_from.iter().chain(&n.offsets_to));
    v.extend(s.medium.iter().flat_map(|m| [m.y, m.v]));
    v.extend(s.l_org_m.iter().chain(&s.pitch_filter));
    v.extend(s.contact.iter().map(|h| h.held_s));
    v.extend(s.levelling_weight.iter().chain(&s.search_m));
    v
}

/// What of a state is not a computed number: equal in every build.
fn state_flags(c: &Controller) -> Vec<bool> {
    let s = c.state();
    let mut v = s.amplitude_clamped.to_vec();
    v.extend(s.contact.iter().flat_map(|h| [h.held, h.loaded_once]));
    v
}

fn controller_state_of(file: &str, version: u16, procedure: fn() -> Controller) {
    let controller_procedure = procedure;
    let bytes = fixture(file, || controller_procedure().encode());
    assert_eq!(&bytes[0..8], b"QCPGSTAT");
    assert_eq!(
        u16::from_le_bytes([bytes[8], bytes[9]]),
        version,
        "format version"
    );
    let mut decoded = Controller::decode(&bytes).expect("decodes");
    // The format: what decodes re-encodes (in the current version) to the same controller.
    let mut again = Controller::decode(&decoded.encode()).expect("re-decodes");
    assert!(again == decoded, "re-encoded state differs");
    // The same procedure in this build: the same state to rounding.
    let mut expected = controller_procedure();
    assert_eq!(decoded.params(), expected.params());
    assert_eq!(decoded.inputs(), expected.inputs());
    assert_eq!(decoded.state().gait, expected.state().gait);
    assert_eq!(state_flags(&decoded), state_flags(&expected));
    assert!(
        all_close(&state_numbers(&decoded), &state_numbers(&expected)),
        "decoded state differs beyond rounding"
    );
    // A controller encoded and decoded goes on bit for bit as the original
    // (its caches are derived, not stored), and the fixture's state as this build's.
    let mut original = controller_procedure();
    let mut copy = Controller::decode(&original.encode()).expect("decodes");
    for _ in 0..500 {
        for c in [
            &mut decoded,
            &mut again,
            &mut expected,
            &mut original,
            &mut copy,
        ] {
            c.step(H).unwrap();
        }
        let bits = |c: &Controller| c.outputs().command_rad.map(f64::to_bits);
        assert_eq!(bits(&decoded), bits(&again));
        assert_eq!(bits(&copy), bits(&original));
        assert!(all_close(
            &decoded.outputs().command_rad,
            &expected.outputs().command_rad
        ));
    }
}

#[test]
fn controller_state_of_format_1_decodes_to_the_same_state() {
    controller_state_decodes_to_the_same_state("controller_state_v1.hex", 1);
}

#[test]
fn controller_state_of_format_2_decodes_to_the_same_state() {
    controller_state_decodes_to_the_same_state("controller_state_v2.hex", 2);
}

#[test]
fn controller_state_of_format_3_decodes_to_the_same_state() {
    controller_state_decodes_to_the_same_state("controller_state_v3.hex", 3);
}

#[test]
fn controller_state_of_format_4_decodes_to_the_same_state() {
    let c = reflex_procedure();
    assert!(c.state().search_m.iter().any(|&s| s > 0.0));
    assert!(c.state().levelling_weight.iter().any(|&w| w > 0.0));
    controller_state_of("controller_state_v4.hex", 4, reflex_procedure);
}

fn measured(k: usize) -> Vec<f64> {
    let t = k as f64 * H;
    let mut v = vec![0.05 * (3.0 * t).sin()];
    v.extend((0..8).map(|j| 0.5 + 0.1 * (2.0 * t + j as f64).sin()));
    v
}

fn measured_vrs() -> Vec<u32> {
    let mut v = vec![vr("pitch")];
    for leg in ["LF", "RF", "LH", "RH"] {
        for joint in ["hip", "knee"] {
            v.push(vr(&format!("{leg}.{joint}.angle")));
        }
    }
    v
}

/// An FMU instance with parameters set, 0.5 s of stepping with measured inputs.
fn fmu_procedure(f: &Fmu) {
    assert_eq!(f.setup(), fmi2Status_fmi2OK);
    assert_eq!(f.enter(), fmi2Status_fmi2OK);
    assert_eq!(f.set_real(&[vr("mu")], &[0.04]), fmi2Status_fmi2OK);
    assert_eq!(f.set_integer(&[vr("gait")], &[2]), fmi2Status_fmi2OK);
    assert_eq!(
        f.set_boolean(&[vr("amplitudeAdjustment")], &[0]),
        fmi2Status_fmi2OK
    );
    assert_eq!(f.exit(), fmi2Status_fmi2OK);
    let vrs = measured_vrs();
    for k in 0..500 {
        assert_eq!(f.set_real(&vrs, &measured(k)), fmi2Status_fmi2OK);
        assert_eq!(f.step(k as f64 * H, H), fmi2Status_fmi2OK);
    }
}

fn output_vrs() -> Vec<u32> {
    let mut v = Vec::new();
    for leg in ["LF", "RF", "LH", "RH"] {
        for joint in ["hip", "knee"] {
            for what in ["command", "commandRate", "torque", "medium"] {
                v.push(vr(&format!("{leg}.{joint}.{what}")));
            }
        }
        for what in ["x", "z", "amplitude", "legLength"] {
            v.push(vr(&format!("{leg}.{what}")));
        }
    }
    v.push(vr("compensationPitch"));
    v
}

fn fmu_state_decodes_to_the_same_state(file: &str, version: u16) {
    let bytes = fixture(file, || {
        let f = Fmu::instantiate("writer");
        fmu_procedure(&f);
        f.serialize()
    });
    assert_eq!(&bytes[0..8], b"QCPGFMU2");
    assert_eq!(
        u16::from_le_bytes([bytes[8], bytes[9]]),
        version,
        "format version"
    );
    let restored = Fmu::instantiate("restored");
    assert_eq!(restored.restore(&bytes), fmi2Status_fmi2OK, "decodes");
    // The format: the restored state, serialized again (current format) and
    // restored, is the same state.
    let again = Fmu::instantiate("again");
    assert_eq!(again.restore(&restored.serialize()), fmi2Status_fmi2OK);
    assert_eq!(again.serialize(), restored.serialize());
    // The same procedure in this build: the same outputs to rounding (see
    // REBUILT_TOLERANCE).
    let expected = Fmu::instantiate("expected");
    fmu_procedure(&expected);
    let outs = output_vrs();
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
    assert!(all_close(
        &restored.get_real(&outs).1,
        &expected.get_real(&outs).1
    ));
    // The parameters as set, too.
    let params = [vr("mu"), vr("couplingGain")];
    assert_eq!(restored.get_real(&params).1, vec![0.04, 2.0]);
    let vrs = measured_vrs();
    for k in 500..800 {
        for f in [&restored, &again, &expected] {
            assert_eq!(f.set_real(&vrs, &measured(k)), fmi2Status_fmi2OK);
            assert_eq!(f.step(k as f64 * H, H), fmi2Status_fmi2OK);
        }
        assert_eq!(
            bits(restored.get_real(&outs).1),
            bits(again.get_real(&outs).1)
        );
        assert!(all_close(
            &restored.get_real(&outs).1,
            &expected.get_real(&outs).1
        ));
    }
}

#[test]
fn fmu_state_of_format_1_decodes_to_the_same_state() {
    fmu_state_decodes_to_the_same_state("fmu_state_v1.hex", 1);
}

#[test]
fn fmu_state_of_format_2_decodes_to_the_same_state() {
    fmu_state_decodes_to_the_same_state("fmu_state_v2.hex", 2);
}

/// FNV-1a 64 of every output bit of a 4 s closed-loop-like run of the paper's
/// CPG (time-varying measured inputs), with `params`.
fn paper_run_hash(params: Params, inputs: Inputs) -> u64 {
    let mut c = Controller::new(params, inputs).expect("valid");
    let mut bytes = Vec::new();
    for k in 0..4000 {
        let m = measured(k);
        let mut i = c.inputs().clone();
        i.pitch_rad = m[0];
        i.joint_angle_rad.copy_from_slice(&m[1..]);
        c.set_inputs(i).expect("valid");
        c.step(H).expect("step");
        let o = c.outputs();
        for v in o
            .command_rad
            .iter()
            .chain(&o.command_rate_rad_s)
            .chain(&o.torque_nm)
            .chain(&o.medium_rad)
            .chain(&o.x)
            .chain(&o.z)
            .chain(&o.amplitude_rad)
            .chain(&o.leg_length_m)
        {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        bytes.extend(o.stance.map(u8::from));
    }
    quadruped_cpg::frame::fnv1a64(&bytes)
}

/// The outputs of the paper's CPG, bit for bit (a hash in `tests/data`).
///
/// The hash was last rewritten by the controller-speed work of issue 11 (item
/// 3): the coupling table finds the constant part of each rotation by the side
/// of a boundary angle a leg is on (a cross product) instead of from its atan2,
/// which decides differently only within rounding of a boundary, where both
/// sides give the same rotation to rounding. The oscillators start exactly on
/// such boundaries (at the gait's phases), so the outputs changed at the
/// rounding level. Before that, the coupling rotations from cached (cos, sin)
/// pairs and the oscillators' angles from an inlined atan2 had done the same.
/// Each change is bounded against the outputs of the code before it by
/// `tests/reference_trajectory.rs` (1e-9 rad); this hash guards every later
/// change, bit for bit.
#[test]
fn the_paper_cpg_gives_the_outputs_it_always_gave() {
    let hash = fixture("paper_cpg_outputs.hex", || {
        paper_run_hash(Params::default(), Inputs::default())
            .to_le_bytes()
            .to_vec()
    });
    let mut expected = [0u8; 8];
    expected.copy_from_slice(&hash);
    let expected = u64::from_le_bytes(expected);
    assert_eq!(
        paper_run_hash(Params::default(), Inputs::default()),
        expected
    );
    // Contact feedback on, but no force connected (all 0): the paper's CPG still.
    let feedback = Params {
        contact_feedback: true,
        ..Params::default()
    };
    assert_eq!(paper_run_hash(feedback, Inputs::default()), expected);
}
