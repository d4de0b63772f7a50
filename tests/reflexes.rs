//! The reflexes beyond the paper (`src/controller/reflex.rs`): roll levelling,
//! touch-down search and posture-pitch compensation; each off by default
//! (the paper's outputs bit for bit: also `tests/state_compat.rs`'s hash).

mod common;

use quadruped_cpg::controller::params::ConfigError;
use quadruped_cpg::controller::{JOINT_COUNT, LEG_COUNT, joint_index};
use quadruped_cpg::{Controller, Inputs, Joint, Leg, Outputs, Params};

const H: f64 = 1e-3;

fn controller(params: Params, inputs: Inputs) -> Controller {
    Controller::new(params, inputs).expect("valid configuration")
}

/// Foot of leg commands (contract angles): ahead of and below the hip, m.
fn foot(p: &Params, o: &Outputs, leg: Leg) -> (f64, f64) {
    let (l1, l2) = (p.thigh_length_m, p.shank_length_m);
    let hip = o.command_rad[joint_index(leg, Joint::Hip)];
    let knee = o.command_rad[joint_index(leg, Joint::Knee)];
    (
        l1 * hip.sin() + l2 * (hip - knee).sin(),
        l1 * hip.cos() + l2 * (hip - knee).cos(),
    )
}

/// Two controllers stepped side by side: `a` with `pa`, `b` with `pb`, the
/// same inputs; `f` sees both outputs after each step.
fn side_by_side(
    pa: Params,
    pb: Params,
    inputs: &Inputs,
    seconds: f64,
    mut f: impl FnMut(usize, &Controller, &Outputs, &Outputs),
) {
    let mut a = controller(pa, inputs.clone());
    let mut b = controller(pb, inputs.clone());
    for k in 0..(seconds / H).round() as usize {
        a.step(H).unwrap();
        b.step(H).unwrap();
        f(k, &b, &a.outputs(), &b.outputs());
    }
}

#[test]
fn switched_off_the_reflexes_ignore_roll_and_force() {
    // The inputs they read change nothing while they are off, bit for bit.
    let quiet = Inputs::default();
    let loud = Inputs {
        roll_rad: 0.3,
        foot_force_n: [0.0, 50.0, 5.0, 1e3],
        ..Inputs::default()
    };
    let mut a = controller(Params::default(), quiet);
    let mut b = controller(Params::default(), loud);
    for _ in 0..3000 {
        a.step(H).unwrap();
        b.step(H).unwrap();
        assert_eq!(a.outputs(), b.outputs());
    }
    let s = b.state();
    assert_eq!(s.levelling_weight, [0.0; LEG_COUNT]);
    assert_eq!(s.search_m, [0.0; LEG_COUNT]);
}

fn levelling() -> Params {
    Params {
        levelling: true,
        ..Params::default()
    }
}

#[test]
fn levelling_lowers_the_low_side_and_raises_the_high_side_in_stance_only() {
    // Left side up by 0.05 rad: e = −k·roll·y = ∓0.015 m (left raised, right lowered).
    for (roll, expected) in [(0.05, 0.015), (0.5, 0.03)] {
        let inputs = Inputs {
            roll_rad: roll,
            ..Inputs::default()
        };
        let p = levelling();
        let mut stance_since = [0usize; LEG_COUNT];
        let (mut late_stance, mut mid_swing) = (0, 0);
        side_by_side(
            Params::default(),
            p.clone(),
            &inputs,
            6.0,
            |k, c, off, on| {
                for leg in Leg::ALL {
                    let i = leg as usize;
                    if !on.stance[i] {
                        stance_since[i] = k + 1;
                    }
                    if k < 2000 {
                        continue;
                    }
                    let sign = if leg.is_left() { -1.0 } else { 1.0 };
                    let (fo, fd) = (foot(&p, off, leg), foot(&p, on, leg));
                    let w = c.state().levelling_weight[i];
                    assert_eq!(on.levelling_offset_m[i], w * sign * expected);
                    if on.stance[i] {
                        // The foot is lowered by e at the same x, exactly.
                        assert!((fd.0 - fo.0).abs() < 1e-12, "{leg:?} x");
                        assert!(
                            (fd.1 - fo.1 - w * sign * expected).abs() < 1e-12,
                            "{leg:?}: {} vs {}",
                            fd.1 - fo.1,
                            w * sign * expected
                        );
                        // After the blend (0.25 s = 8 blend times into the stance) it is all of e.
                        if k - stance_since[i] > 250 {
                            assert!((fd.1 - fo.1 - sign * expected).abs() < 1e-5, "{leg:?}");
                            late_stance += 1;
                        }
                    } else if on.z[i] < -0.99 * on.amplitude_rad[i] {
                        // Mid-swing, about 0.12 s after lift-off: w ≈ e^(−0.12/0.03) ≈ 2 %;
                        // the foot within 5 % of the stance's offset (the flexion
                        // rides on top, so not exactly w·e).
                        assert!(w < 0.03, "{leg:?} w {w}");
                        let moved = (fd.1 - fo.1).hypot(fd.0 - fo.0);
                        assert!(moved < 0.05 * expected, "{leg:?}: {moved}");
                        mid_swing += 1;
                    }
                }
            },
        );
        assert!(
            late_stance > 1000 && mid_swing > 50,
            "{late_stance} {mid_swing}"
        );
    }
}

fn search() -> Params {
    Params {
        touchdown_search: true,
        ..Params::default()
    }
}

#[test]
fn an_unloaded_early_stance_foot_reaches_down_at_search_speed_and_holds_when_loaded() {
    let p = search();
    let leg = Leg::LF;
    let i = leg as usize;
    let mut c = controller(p.clone(), Inputs::default());
    let mut reference = controller(Params::default(), Inputs::default());
    let both = |c: &mut Controller, r: &mut Controller| {
        c.step(H).unwrap();
        r.step(H).unwrap();
        (r.outputs(), c.outputs())
    };
    // Past the start-up, to a lift-off of LF, then to its next touch-down.
    for _ in 0..3000 {
        both(&mut c, &mut reference);
    }
    while c.outputs().stance[i] {
        both(&mut c, &mut reference);
    }
    let mut released = vec![];
    while !c.outputs().stance[i] {
        let (_, on) = both(&mut c, &mut reference);
        released.push(on.search_depth_m[i]);
    }
    // Released in swing: s·e^(−t/0.06), from the cap (every stance searches with force 0).
    assert!(released[0] > 0.024 && *released.last().unwrap() < 0.025 * (-0.2_f64 / 0.06).exp());
    // Stance, first half: grows by searchSpeed·H per step (the first step from the swing's rest).
    let mut depths = vec![];
    let mut on = c.outputs();
    let mut off;
    while on.x[i] > 0.0 && on.search_depth_m[i] < p.search_depth_m {
        let s0 = on.search_depth_m[i];
        (off, on) = both(&mut c, &mut reference);
        if !on.stance[i] || on.x[i] <= 0.0 {
            break;
        }
        let ds = on.search_depth_m[i] - s0;
        assert!(
            (ds - p.search_speed_m_s * H).abs() < 1e-12 || on.search_depth_m[i] == p.search_depth_m,
            "{ds}"
        );
        let (fo, fd) = (foot(&p, &off, leg), foot(&p, &on, leg));
        assert!((fd.1 - fo.1 - on.search_depth_m[i]).abs() < 1e-12);
        assert!((fd.0 - fo.0).abs() < 1e-12);
        depths.push(on.search_depth_m[i]);
        // Its rate: searchSpeed until the cap.
        if on.search_depth_m[i] < p.search_depth_m {
            let s = c.state().search_m[i];
            assert!(s < p.search_depth_m);
        }
    }
    assert_eq!(*depths.last().unwrap(), p.search_depth_m, "reaches the cap");
    assert!(depths.len() > 150, "{}", depths.len()); // 0.025/0.15 = 0.167 s
    // The next stance: loaded after 50 ms, the reach holds for the rest of the stance.
    while c.outputs().stance[i] {
        both(&mut c, &mut reference);
    }
    while !c.outputs().stance[i] {
        both(&mut c, &mut reference);
    }
    for _ in 0..50 {
        both(&mut c, &mut reference);
    }
    let mut loaded = c.inputs().clone();
    loaded.foot_force_n[i] = p.search_force_n;
    c.set_inputs(loaded).unwrap();
    let held = c.outputs().search_depth_m[i];
    assert!(held > 0.005 && held < 0.01, "{held}");
    while c.outputs().stance[i] {
        let (off, on) = both(&mut c, &mut reference);
        if on.stance[i] {
            assert_eq!(on.search_depth_m[i], held);
            assert!((foot(&p, &on, leg).1 - foot(&p, &off, leg).1 - held).abs() < 1e-12);
        }
    }
}

/// 4 s of `p` with no force connected, `check(before, after)` at every step RH takes in the second
/// half of its stance (where the search holds its reach); how many there were.
fn second_half_stance_steps(p: Params, mut check: impl FnMut(&Outputs, &Outputs)) -> usize {
    let mut c = controller(p, Inputs::default());
    let i = Leg::RH as usize;
    let mut checked = 0;
    let mut last = c.outputs();
    for _ in 0..4000 {
        c.step(H).unwrap();
        let o = c.outputs();
        if o.stance[i] && last.stance[i] && last.x[i] <= 0.0 {
            check(&last, &o);
            checked += 1;
        }
        last = o;
    }
    checked
}

#[test]
fn the_search_holds_in_the_second_half_of_the_stance() {
    let i = Leg::RH as usize;
    let checked = second_half_stance_steps(search(), |last, o| {
        assert_eq!(o.search_depth_m[i], last.search_depth_m[i]);
    });
    assert!(checked > 500, "{checked}");
}

#[test]
fn with_a_hold_time_a_held_reach_returns_in_the_second_half_of_the_stance() {
    let p = Params {
        search_hold_time_s: 0.25,
        ..search()
    };
    let i = Leg::RH as usize;
    let hold = p.search_hold_time_s;
    let checked = second_half_stance_steps(p, |last, o| {
        // held (the second half of the stance): s e^(-H/holdTime) per step, no longer constant
        let expected = last.search_depth_m[i] * (-H / hold).exp();
        assert!((o.search_depth_m[i] - expected).abs() < 1e-15, "{o:?}");
        assert!(o.search_depth_m[i] < last.search_depth_m[i]);
    });
    assert!(checked > 500, "{checked}");
}

#[test]
fn the_posture_pitch_of_crouched_front_legs_is_the_formula_and_nose_down() {
    let mut inputs = Inputs::default();
    for leg in [Leg::LF, Leg::RF] {
        inputs.target_rad[joint_index(leg, Joint::Knee)] = 1.4;
    }
    let p = Params {
        posture_pitch_compensation: true,
        ..Params::default()
    };
    let nobc = Params {
        bias_compensation: false,
        ..Params::default()
    };
    let (l1, l2) = (p.thigh_length_m, p.shank_length_m);
    let mut last: Option<f64> = None;
    let mut checked = 0;
    side_by_side(nobc, p.clone(), &inputs, 3.0, |_, _, off, on| {
        let m = &on.medium_rad;
        let z = |leg: Leg| {
            let (h, k) = (
                m[joint_index(leg, Joint::Hip)],
                m[joint_index(leg, Joint::Knee)],
            );
            -(l1 * h.cos() + l2 * (h - k).cos())
        };
        let zf = 0.5 * (z(Leg::LF) + z(Leg::RF));
        let zh = 0.5 * (z(Leg::LH) + z(Leg::RH));
        let expected = (zh - zf).atan2(2.0 * p.hip_half_length_m);
        assert!((on.compensation_pitch_rad - expected).abs() < 1e-15);
        // Every hip: the uncompensated command minus it; the knees unchanged.
        for leg in Leg::ALL {
            let (hip, knee) = (joint_index(leg, Joint::Hip), joint_index(leg, Joint::Knee));
            assert!((off.command_rad[hip] - expected - on.command_rad[hip]).abs() < 1e-15);
            assert_eq!(off.command_rad[knee], on.command_rad[knee]);
        }
        // Its rate is in the hip command rates: the central difference.
        let rate = off.command_rate_rad_s[0] - on.command_rate_rad_s[0];
        if let Some(before) = last {
            // (on.compensation_pitch − before)/H is a one-sided difference: O(H) off.
            let fd = (on.compensation_pitch_rad - before) / H;
            assert!(
                (fd - rate).abs() < 2e-3 * rate.abs().max(1e-3) + 1e-4,
                "{fd} vs {rate}"
            );
            checked += 1;
        }
        last = Some(on.compensation_pitch_rad);
    });
    assert!(checked > 2000);
    // Front legs crouched: front hips lower, nose down, negative in the contract.
    let mut c = controller(p.clone(), inputs.clone());
    c.step(3.0).unwrap();
    let o = c.outputs();
    assert!(
        o.compensation_pitch_rad < -0.05,
        "{}",
        o.compensation_pitch_rad
    );
    // The paper's posture: level, 0; and no compensation at all without biasCompensation.
    let c = controller(p.clone(), Inputs::default());
    assert_eq!(c.outputs().compensation_pitch_rad, 0.0);
    let mut c = controller(
        Params {
            bias_compensation: false,
            ..p
        },
        inputs,
    );
    c.step(1.0).unwrap();
    assert_eq!(c.outputs().compensation_pitch_rad, 0.0);
}

/// Every reflex on, with the stance geometry: the controller under test of the
/// step-size, rate and codec tests.
fn all_on() -> (Params, Inputs) {
    (
        Params {
            levelling: true,
            touchdown_search: true,
            posture_pitch_compensation: true,
            stance_height_compensation: true,
            constant_speed_sweep: true,
            search_hold_time_s: 0.25,
            ..Params::default()
        },
        Inputs {
            roll_rad: -0.04,
            foot_force_n: [0.0, 30.0, 0.0, 10.0],
            target_rad: {
                let mut t = Inputs::default().target_rad;
                t[1] = 1.2;
                t
            },
            ..Inputs::default()
        },
    )
}

#[test]
fn results_do_not_depend_on_the_callers_step_with_every_reflex_on() {
    // Tolerance 1e-9 rad / m: equal internal substeps (0.5 ms) in every case, so
    // the runs differ only by rounding in the time bookkeeping.
    let (p, i) = all_on();
    let finals: Vec<Controller> = [1e-3_f64, 5e-3, 20e-3]
        .iter()
        .map(|&h| {
            let mut c = controller(p.clone(), i.clone());
            for _ in 0..(6.0 / h).round() as usize {
                c.step(h).unwrap();
            }
            c
        })
        .collect();
    let o0 = finals[0].outputs();
    assert!(o0.search_depth_m.iter().any(|&s| s > 0.0));
    assert!(o0.levelling_offset_m.iter().any(|&e| e != 0.0));
    for c in &finals[1..] {
        let o = c.outputs();
        for j in 0..JOINT_COUNT {
            assert!(
                (o.command_rad[j] - o0.command_rad[j]).abs() < 1e-9,
                "joint {j}"
            );
        }
        for l in 0..LEG_COUNT {
            assert!((o.search_depth_m[l] - o0.search_depth_m[l]).abs() < 1e-9);
            assert!((o.levelling_offset_m[l] - o0.levelling_offset_m[l]).abs() < 1e-9);
        }
    }
}

#[test]
fn command_rates_are_the_time_derivatives_with_every_reflex_on() {
    // Central differences over ±10 µs of the commands against the analytic
    // rates, every joint, 1.5 s of a walk with every reflex on and under way:
    // within 1e-4·(1 + |rate|) rad/s (the stance-height compensation's knee
    // rate in swing agrees to about 2e-5 relative, with or without the reflexes;
    // the IK functions' own rates agree to 1e-6 in tests of src/controller/stance.rs)
    // except at the kinks, where a rate steps within one
    // step (the stance switches, at which eq. (3)'s ω, the levelling weight's
    // rate and the sweep's shape change, and the search reaching its cap):
    // a few samples per switch, 0.2 % of them at most.
    const FINE: f64 = 1e-5;
    for levelling_only in [true, false] {
        let (mut p, i) = all_on();
        if levelling_only {
            p = Params {
                levelling: true,
                ..Params::default()
            };
        }
        let mut c = controller(p, i);
        c.step(2.0).unwrap();
        let mut window = std::collections::VecDeque::new();
        let (mut good, mut all) = (0, 0);
        for _ in 0..150_000 {
            c.step(FINE).unwrap();
            window.push_back(c.outputs());
            if window.len() < 3 {
                continue;
            }
            for j in 0..JOINT_COUNT {
                let fd = (window[2].command_rad[j] - window[0].command_rad[j]) / (2.0 * FINE);
                all += 1;
                let rate = window[1].command_rate_rad_s[j];
                if (fd - rate).abs() < 1e-4 * (1.0 + rate.abs()) {
                    good += 1;
                }
            }
            window.pop_front();
        }
        assert!(
            good as f64 > 0.998 * f64::from(all),
            "levelling only {levelling_only}: {good} of {all}"
        );
    }
}

#[test]
fn the_reflex_state_round_trips_through_the_codec() {
    let (p, i) = all_on();
    let mut c = controller(p, i);
    c.step(1.777).unwrap();
    assert!(c.state().search_m.iter().any(|&s| s > 0.0 && s < 0.025));
    assert!(
        c.state()
            .levelling_weight
            .iter()
            .any(|&w| w > 0.0 && w < 1.0)
    );
    let mut d = Controller::decode(&c.encode()).unwrap();
    assert!(d == c);
    for _ in 0..500 {
        c.step(H).unwrap();
        d.step(H).unwrap();
        assert_eq!(c.outputs(), d.outputs());
    }
}

#[test]
fn reflex_values_out_of_range_are_refused_with_name_and_range() {
    let mut c = controller(Params::default(), Inputs::default());
    let before = c.clone();
    let bad_roll = Inputs {
        roll_rad: 2.0,
        ..Inputs::default()
    };
    assert_eq!(
        c.set_inputs(bad_roll).unwrap_err().to_string(),
        "`roll` = 2 is out of its valid range [-1.5707963267948966, 1.5707963267948966] rad"
    );
    let d = Params::default;
    for (p, message) in [
        (
            Params {
                levelling_gain: 11.0,
                ..d()
            },
            "`levellingGain` = 11 is out of its valid range [0, 10]",
        ),
        (
            Params {
                levelling_limit_m: -0.01,
                ..d()
            },
            "`levellingLimit` = -0.01 is out of its valid range [0, 0.2] m",
        ),
        (
            Params {
                levelling_blend_time_s: 0.0,
                ..d()
            },
            "`levellingBlendTime` = 0 is out of its valid range [0.001, 1] s",
        ),
        (
            Params {
                hip_half_width_m: f64::NAN,
                ..d()
            },
            "`hipHalfWidth` = NaN is out of its valid range [0.01, 2] m",
        ),
        (
            Params {
                search_speed_m_s: 3.0,
                ..d()
            },
            "`searchSpeed` = 3 is out of its valid range [0, 2] m/s",
        ),
        (
            Params {
                search_depth_m: 0.3,
                ..d()
            },
            "`searchDepth` = 0.3 is out of its valid range [0, 0.2] m",
        ),
        (
            Params {
                search_force_n: -1.0,
                ..d()
            },
            "`searchForce` = -1 is out of its valid range [0, 10000] N",
        ),
        (
            Params {
                search_release_time_s: 2.0,
                ..d()
            },
            "`searchReleaseTime` = 2 is out of its valid range [0.001, 1] s",
        ),
        (
            Params {
                hip_half_length_m: 0.0,
                ..d()
            },
            "`hipHalfLength` = 0 is out of its valid range [0.01, 5] m",
        ),
    ] {
        let e = c.set_params(p).unwrap_err();
        assert!(matches!(e, ConfigError::Value(_)));
        assert_eq!(e.to_string(), message);
    }
    assert!(c == before);
}

/// Through the FMI functions: bad values refused, nothing changes; the
/// switches are tunable between steps; the outputs show the reflexes.
#[test]
fn the_fmu_refuses_bad_reflex_values_and_shows_the_reflexes() {
    use common::*;
    let f = Fmu::instantiate("reflexes");
    assert_eq!(f.setup(), fmi2Status_fmi2OK);
    assert_eq!(f.enter(), fmi2Status_fmi2OK);
    assert_eq!(
        f.set_real(&[vr("searchDepth")], &[0.5]),
        fmi2Status_fmi2Error
    );
    assert_eq!(f.set_real(&[vr("searchDepth")], &[0.02]), fmi2Status_fmi2OK);
    assert_eq!(f.exit(), fmi2Status_fmi2OK);
    let before = f.serialize();
    assert_eq!(f.set_real(&[vr("roll")], &[-2.0]), fmi2Status_fmi2Error);
    assert_eq!(f.set_real(&[vr("roll")], &[f64::NAN]), fmi2Status_fmi2Error);
    assert_eq!(f.serialize(), before, "nothing applied");
    assert_eq!(f.set_real(&[vr("roll")], &[0.05]), fmi2Status_fmi2OK);
    for name in ["levelling", "touchdownSearch", "posturePitchCompensation"] {
        assert_eq!(
            f.set_boolean(&[vr(name)], &[1]),
            fmi2Status_fmi2OK,
            "{name}"
        );
    }
    for k in 0..2000 {
        assert_eq!(f.step(k as f64 * H, H), fmi2Status_fmi2OK);
    }
    let (s, v) = f.get_real(&[
        vr("LF.levellingOffset"),
        vr("RF.levellingOffset"),
        vr("LF.searchDepth"),
        vr("RH.searchDepth"),
    ]);
    assert_eq!(s, fmi2Status_fmi2OK);
    // Left side up: left feet raised (≤ 0), right feet lowered (≥ 0); the
    // search at most its depth, and somewhere under way with no force.
    assert!(v[0] <= 0.0 && v[1] >= 0.0, "{v:?}");
    assert!(v[0] < 0.0 || v[1] > 0.0, "{v:?}");
    assert!(v[2] <= 0.02 && v[3] <= 0.02, "{v:?}");
}

#[test]
fn with_search_whole_stance_an_unloaded_late_stance_foot_reaches_on_and_a_loaded_one_holds() {
    // A slow reach, so that the first half of the stance does not end at the cap.
    let p = Params {
        search_whole_stance: true,
        search_speed_m_s: 0.02,
        ..search()
    };
    let half = Params {
        search_whole_stance: false,
        ..p.clone()
    };
    let i = Leg::RH as usize;
    let (mut whole, mut first_half) = (
        controller(p.clone(), Inputs::default()),
        controller(half, Inputs::default()),
    );
    let (mut grew, mut held) = (0, 0);
    let mut last = whole.outputs();
    for k in 0..4000 {
        // Loaded from step 3000 on: the whole-stance search holds like the first-half one.
        if k == 3000 {
            for c in [&mut whole, &mut first_half] {
                let mut loaded = c.inputs().clone();
                loaded.foot_force_n[i] = p.search_force_n;
                c.set_inputs(loaded).unwrap();
            }
        }
        whole.step(H).unwrap();
        first_half.step(H).unwrap();
        let (o, h) = (whole.outputs(), first_half.outputs());
        if o.stance[i]
            && last.stance[i]
            && last.x[i] <= 0.0
            && last.search_depth_m[i] < p.search_depth_m
        {
            let ds = o.search_depth_m[i] - last.search_depth_m[i];
            if k < 3000 {
                assert!((ds - p.search_speed_m_s * H).abs() < 1e-12, "{k}: {ds}");
                assert!(h.search_depth_m[i] < o.search_depth_m[i] || h.search_depth_m[i] == 0.0);
                grew += 1;
            } else {
                assert_eq!(ds, 0.0, "{k}");
                held += 1;
            }
        }
        last = o;
    }
    assert!(grew > 500 && held > 100, "{grew} {held}");
}
