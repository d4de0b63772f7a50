//! Bytes written by earlier builds still decode to the same state.
//!
//! `tests/data/*.hex` were written by the code of the commit that added them
//! (`WRITE_STATE_FIXTURES=1 cargo test --release --test state_compat` rewrites
//! them with the current code: do that only when a format's version is bumped,
//! into a new file, and keep the old ones). Each test rebuilds the same state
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
    if std::env::var_os("WRITE_STATE_FIXTURES").is_some() {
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

#[test]
fn controller_state_of_format_1_decodes_to_the_same_state() {
    let bytes = fixture("controller_state_v1.hex", || {
        controller_procedure().encode()
    });
    assert_eq!(&bytes[0..8], b"QCPGSTAT");
    assert_eq!(
        u16::from_le_bytes([bytes[8], bytes[9]]),
        1,
        "format version 1"
    );
    let mut decoded = Controller::decode(&bytes).expect("format 1 decodes");
    let mut expected = controller_procedure();
    assert!(decoded == expected, "decoded state differs");
    for _ in 0..500 {
        decoded.step(H).unwrap();
        expected.step(H).unwrap();
        assert_eq!(
            decoded.outputs().command_rad.map(f64::to_bits),
            expected.outputs().command_rad.map(f64::to_bits)
        );
    }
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

#[test]
fn fmu_state_of_format_1_decodes_to_the_same_state() {
    let bytes = fixture("fmu_state_v1.hex", || {
        let f = Fmu::instantiate("writer");
        fmu_procedure(&f);
        f.serialize()
    });
    assert_eq!(&bytes[0..8], b"QCPGFMU2");
    assert_eq!(
        u16::from_le_bytes([bytes[8], bytes[9]]),
        1,
        "format version 1"
    );
    let restored = Fmu::instantiate("restored");
    assert_eq!(
        restored.restore(&bytes),
        fmi2Status_fmi2OK,
        "format 1 decodes"
    );
    let expected = Fmu::instantiate("expected");
    fmu_procedure(&expected);
    let outs = output_vrs();
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
    assert_eq!(
        bits(restored.get_real(&outs).1),
        bits(expected.get_real(&outs).1)
    );
    // The parameters as set, too.
    let params = [vr("mu"), vr("couplingGain")];
    assert_eq!(restored.get_real(&params).1, vec![0.04, 2.0]);
    assert_eq!(
        restored.serialize(),
        expected.serialize(),
        "the same state in the current format"
    );
    let vrs = measured_vrs();
    for k in 500..800 {
        for f in [&restored, &expected] {
            assert_eq!(f.set_real(&vrs, &measured(k)), fmi2Status_fmi2OK);
            assert_eq!(f.step(k as f64 * H, H), fmi2Status_fmi2OK);
        }
        assert_eq!(
            bits(restored.get_real(&outs).1),
            bits(expected.get_real(&outs).1)
        );
    }
}
