//! The packaged FMU `target/fmu/QuadrupedCpg.fmu` through an independent FMI
//! 2.0 importer, the Rust `fmi` crate: its outputs equal those of the
//! controller library run directly (bit for bit), and an FMU state survives
//! serialization into another instance. `make test` builds the FMU first
//! (`make fmu`).

use std::collections::HashMap;
use std::path::PathBuf;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::{FmiImport, FmiStatus};
use quadruped_cpg::controller::joint_name;
use quadruped_cpg::{Controller, Gait, Inputs, Leg, Outputs, Params};

const H: f64 = 1e-3;

fn import() -> Fmi2Import {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu/QuadrupedCpg.fmu");
    assert!(
        path.exists(),
        "{} is missing: run `make fmu` (or `make test`, which builds it first)",
        path.display()
    );
    fmi::import::from_path(&path).expect("the fmi crate imports the FMU")
}

fn value_references(import: &Fmi2Import) -> HashMap<String, u32> {
    import
        .model_description()
        .get_model_variables()
        .map(|v| (v.name.clone(), v.value_reference))
        .collect()
}

/// Instantiated, initialized with `mu` and `gait` set, in Step Complete.
fn initialized(
    import: &Fmi2Import,
    name: &str,
    vr: &HashMap<String, u32>,
    mu: f64,
    gait: Gait,
) -> InstanceCS {
    let mut inst = import
        .instantiate_cs(name, false, false)
        .expect("instantiate");
    Common::setup_experiment(&mut inst, None, 0.0, None).expect("setup");
    Common::enter_initialization_mode(&mut inst).expect("enter init");
    Common::set_real(&mut inst, &[vr["mu"]], &[mu]).expect("set mu");
    Common::set_integer(&mut inst, &[vr["gait"]], &[gait as i32]).expect("set gait");
    Common::exit_initialization_mode(&mut inst).expect("exit init");
    inst
}

/// Measured values that vary with time, the same for the FMU and the library.
fn measured(k: usize) -> (f64, [f64; 8]) {
    let t = k as f64 * H;
    let pitch = 0.05 * (3.0 * t).sin();
    let angles = std::array::from_fn(|j| 0.5 + 0.1 * (2.0 * t + j as f64).sin());
    (pitch, angles)
}

fn set_measured(inst: &mut InstanceCS, vr: &HashMap<String, u32>, k: usize) {
    let (pitch, angles) = measured(k);
    let mut vrs = vec![vr["pitch"]];
    let mut values = vec![pitch];
    for (j, a) in angles.iter().enumerate() {
        vrs.push(vr[&format!("{}.angle", joint_name(j))]);
        values.push(*a);
    }
    Common::set_real(inst, &vrs, &values).expect("set inputs");
}

/// Every Real output of the FMU, by name.
fn real_outputs(inst: &mut InstanceCS, names: &[String], vr: &HashMap<String, u32>) -> Vec<f64> {
    let vrs: Vec<u32> = names.iter().map(|n| vr[n]).collect();
    let mut out = vec![0.0; vrs.len()];
    Common::get_real(inst, &vrs, &mut out).expect("get outputs");
    out
}

/// The library's value of each named Real output.
fn library_outputs(o: &Outputs, names: &[String]) -> Vec<f64> {
    let mut by_name = HashMap::new();
    for j in 0..8 {
        let n = joint_name(j);
        by_name.insert(format!("{n}.command"), o.command_rad[j]);
        by_name.insert(format!("{n}.commandRate"), o.command_rate_rad_s[j]);
        by_name.insert(format!("{n}.torque"), o.torque_nm[j]);
        by_name.insert(format!("{n}.medium"), o.medium_rad[j]);
    }
    for leg in Leg::ALL {
        let (l, i) = (leg.name(), leg as usize);
        by_name.insert(format!("{l}.x"), o.x[i]);
        by_name.insert(format!("{l}.z"), o.z[i]);
        by_name.insert(format!("{l}.amplitude"), o.amplitude_rad[i]);
        by_name.insert(format!("{l}.legLength"), o.leg_length_m[i]);
        by_name.insert(format!("{l}.levellingOffset"), o.levelling_offset_m[i]);
        by_name.insert(format!("{l}.searchDepth"), o.search_depth_m[i]);
    }
    by_name.insert("compensationPitch".to_owned(), o.compensation_pitch_rad);
    names
        .iter()
        .map(|n| {
            *by_name
                .get(n)
                .unwrap_or_else(|| panic!("no library value for output {n}"))
        })
        .collect()
}

fn real_output_names(import: &Fmi2Import) -> Vec<String> {
    use fmi::fmi2::schema::{Causality, ScalarVariableElement};
    import
        .model_description()
        .get_model_variables()
        .filter(|v| {
            v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_))
        })
        .map(|v| v.name.clone())
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn outputs_equal_the_controller_library_bit_for_bit() {
    let import = import();
    let vr = value_references(&import);
    let names = real_output_names(&import);
    assert_eq!(
        names.len(),
        8 * 4 + 4 * 6 + 1,
        "Real outputs: 4 per joint, 6 per leg, compensationPitch"
    );
    let mut inst = initialized(&import, "inst1", &vr, 0.0225, Gait::Trot);

    let params = Params {
        mu: 0.0225,
        ..Params::default()
    };
    let mut inputs = Inputs {
        gait: Gait::Trot,
        ..Inputs::default()
    };
    let mut ctl = Controller::new(
        std::hint::black_box(params),
        std::hint::black_box(inputs.clone()),
    )
    .expect("valid");
    assert_eq!(
        bits(&real_outputs(&mut inst, &names, &vr)),
        bits(&library_outputs(&ctl.outputs(), &names)),
        "at t = 0"
    );

    for k in 0..1500 {
        set_measured(&mut inst, &vr, k);
        let (pitch, angles) = measured(k);
        inputs.pitch_rad = pitch;
        inputs.joint_angle_rad = angles;
        ctl.set_inputs(inputs.clone()).expect("valid inputs");
        inst.do_step(k as f64 * H, H, true).expect("do_step");
        ctl.step(H).expect("step");
        let fmu = real_outputs(&mut inst, &names, &vr);
        let lib = library_outputs(&ctl.outputs(), &names);
        if bits(&fmu) != bits(&lib) {
            let i = fmu
                .iter()
                .zip(&lib)
                .position(|(a, b)| a.to_bits() != b.to_bits())
                .unwrap_or(0);
            panic!(
                "step {k}: {} = {} from the FMU, {} from the library",
                names[i], fmu[i], lib[i]
            );
        }
    }
    // Booleans too.
    let stance: Vec<u32> = Leg::ALL
        .iter()
        .map(|l| vr[&format!("{}.stance", l.name())])
        .collect();
    let mut got = vec![0; 4];
    Common::get_boolean(&mut inst, &stance, &mut got).expect("get stance");
    let o = ctl.outputs();
    assert_eq!(got, o.stance.map(i32::from).to_vec());
}

#[test]
fn serialized_state_restores_bit_for_bit_in_another_instance() {
    let import = import();
    let vr = value_references(&import);
    let names = real_output_names(&import);
    let mut a = initialized(&import, "a", &vr, 0.04, Gait::Walk);
    for k in 0..700 {
        set_measured(&mut a, &vr, k);
        a.do_step(k as f64 * H, H, true).expect("do_step");
    }
    let state = a.get_fmu_state().expect("get state");
    let bytes = a.serialize_fmu_state(&state).expect("serialize");

    let run = |inst: &mut InstanceCS| -> Vec<Vec<u64>> {
        (700..1000)
            .map(|k| {
                set_measured(inst, &vr, k);
                inst.do_step(k as f64 * H, H, true)
                    .expect("do_step after restore");
                bits(&real_outputs(inst, &names, &vr))
            })
            .collect()
    };
    let first = run(&mut a);

    // The same instance, from the state in memory.
    a.set_fmu_state(&state).ok().expect("set state");
    assert_eq!(run(&mut a), first, "same instance");

    // Another instance, only instantiated, from the bytes.
    let mut b = import
        .instantiate_cs("b", false, false)
        .expect("instantiate b");
    let restored = b.deserialize_fmu_state(&bytes).expect("deserialize");
    b.set_fmu_state(&restored).ok().expect("set state in b");
    assert_eq!(run(&mut b), first, "another instance");

    // A damaged buffer is refused, and b goes on working.
    let mut corrupt = bytes.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 0x40;
    assert!(
        b.deserialize_fmu_state(&corrupt).is_err(),
        "corrupt state accepted"
    );
    assert!(
        b.deserialize_fmu_state(&bytes[..bytes.len() - 1]).is_err(),
        "truncated state accepted"
    );
    b.do_step(1.0, H, true).expect("b still steps");
}
