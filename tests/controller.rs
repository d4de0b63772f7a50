//! The controller against the paper's equations and the contract of DESIGN.md.

use quadruped_cpg::controller::StateDecodeError;
use quadruped_cpg::controller::kinematics::leg_length;
use quadruped_cpg::controller::params::{ConfigError, ranges};
use quadruped_cpg::controller::transition::step_response;
use quadruped_cpg::controller::{JOINT_COUNT, LEG_COUNT, joint_index};
use quadruped_cpg::frame::FrameError;
use quadruped_cpg::{Controller, Gait, Inputs, Joint, Leg, Outputs, Params};
use std::f64::consts::PI;

const H: f64 = 1e-3;

fn controller(params: Params, inputs: Inputs) -> Controller {
    Controller::new(params, inputs).expect("valid configuration")
}

/// Runs for `duration` s at step `H`, recording the outputs after each step.
fn run(c: &mut Controller, duration: f64) -> Vec<Outputs> {
    let n = (duration / H).round() as usize;
    (0..n)
        .map(|_| {
            c.step(H).expect("step");
            c.outputs()
        })
        .collect()
}

/// Times of the local maxima of a sampled signal (parabolic interpolation), s,
/// with `t0` the time of sample 0.
fn maxima(signal: &[f64], t0: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..signal.len() - 1 {
        let (a, b, c) = (signal[k - 1], signal[k], signal[k + 1]);
        if b > a && b >= c {
            let d = 0.5 * (a - c) / (a - 2.0 * b + c);
            out.push(t0 + (k as f64 + d) * H);
        }
    }
    out
}

struct Rhythm {
    period: f64,
    duty: [f64; LEG_COUNT],
    lags: [f64; LEG_COUNT],
    amplitude: [f64; LEG_COUNT],
}

/// Period (from LF's hip maxima), duty factor (share of time with z > 0 over whole periods),
/// lag of each leg's hip maximum behind LF's (fraction of a period) and hip
/// oscillation amplitude (half the peak-to-peak of x) over `record`.
fn rhythm(record: &[Outputs], t0: f64) -> Rhythm {
    let x = |leg: usize| record.iter().map(|o| o.x[leg]).collect::<Vec<_>>();
    let lf = maxima(&x(0), t0);
    let period = (lf[lf.len() - 1] - lf[0]) / (lf.len() - 1) as f64;
    let reference = lf[1];
    let lags = std::array::from_fn(|leg| {
        let m = maxima(&x(leg), t0);
        let next = m
            .iter()
            .copied()
            .find(|&t| t >= reference - 1e-9)
            .expect("a maximum");
        (((next - reference) / period) + 1e-9).rem_euclid(1.0) - 1e-9
    });
    // Over a whole number of periods, from LF's first hip maximum to its last.
    let whole = &record
        [((lf[0] - t0) / H).round() as usize..((lf[lf.len() - 1] - t0) / H).round() as usize];
    let duty = std::array::from_fn(|leg| {
        whole.iter().filter(|o| o.stance[leg]).count() as f64 / whole.len() as f64
    });
    let amplitude = std::array::from_fn(|leg| {
        let v = x(leg);
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &s| (lo.min(s), hi.max(s)));
        0.5 * (hi - lo)
    });
    Rhythm {
        period,
        duty,
        lags,
        amplitude,
    }
}

/// Distance between two lags on the circle of one cycle.
fn lag_error(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

fn inputs_with_gait(gait: Gait) -> Inputs {
    Inputs {
        gait,
        ..Inputs::default()
    }
}

#[test]
fn period_and_duty_factor_follow_eq_3_for_large_b() {
    let params = Params {
        b: 2000.0,
        amplitude_limit_rad: 0.3,
        ..Params::default()
    };
    for (omega_swing, omega_stance) in [
        (4.0 * PI, 4.0 * PI / 3.0),
        (2.0 * PI, 2.0 * PI),
        (3.0 * PI, PI),
    ] {
        let inputs = Inputs {
            omega_swing_rad_s: omega_swing,
            omega_stance_rad_s: omega_stance,
            ..Inputs::default()
        };
        let mut c = controller(params.clone(), inputs);
        run(&mut c, 5.0);
        let r = rhythm(&run(&mut c, 10.0), 0.0);
        let period = PI / omega_swing + PI / omega_stance;
        let duty = (PI / omega_stance) / period;
        assert!(
            (r.period / period - 1.0).abs() < 0.02,
            "period {} vs π/ω_swing + π/ω_stance = {period}",
            r.period
        );
        for leg in 0..LEG_COUNT {
            assert!(
                (r.duty[leg] / duty - 1.0).abs() < 0.02,
                "leg {leg}: duty {} vs {duty}",
                r.duty[leg]
            );
        }
    }
}

#[test]
fn every_gait_converges_to_its_phase_lags() {
    for gait in Gait::ALL {
        // Start from another gait's phases so the coupling has work to do.
        let start = if gait == Gait::Walk {
            Gait::Bound
        } else {
            Gait::Walk
        };
        let mut c = controller(Params::default(), inputs_with_gait(start));
        c.set_inputs(inputs_with_gait(gait)).expect("valid");
        run(&mut c, 15.0);
        let r = rhythm(&run(&mut c, 5.0), 0.0);
        for leg in 0..LEG_COUNT {
            let want = gait.lags()[leg];
            assert!(
                lag_error(r.lags[leg], want) < 0.01,
                "{}: leg {leg} lags {:.4} of a cycle, want {want}",
                gait.name(),
                r.lags[leg]
            );
        }
    }
}

#[test]
fn hip_amplitude_is_sqrt_mu_despite_the_coupling() {
    for (mu, coupling_gain) in [(0.04, 2.0), (0.01, 5.0), (0.09, 0.5)] {
        for gait in Gait::ALL {
            let params = Params {
                mu,
                coupling_gain,
                ..Params::default()
            };
            let mut c = controller(params, inputs_with_gait(gait));
            run(&mut c, 5.0);
            let r = rhythm(&run(&mut c, 3.0), 0.0);
            for leg in 0..LEG_COUNT {
                let a = r.amplitude[leg];
                assert!(
                    (a / mu.sqrt() - 1.0).abs() < 0.02,
                    "μ {mu}, K {coupling_gain}, {gait:?} leg {leg}: amplitude {a}"
                );
                // The hip command is the medium value plus x (no pitch here).
                let o = c.outputs();
                let hip = joint_index(Leg::ALL[leg], Joint::Hip);
                assert!((o.command_rad[hip] - o.medium_rad[hip] - o.x[leg]).abs() < 1e-15);
            }
        }
    }
}

#[test]
fn medium_value_follows_eq_7_and_reaches_0_997_at_t_equal_transition_time() {
    // Amplitude 0 so the hip command is the medium value alone.
    let params = Params {
        mu: 0.0,
        ..Params::default()
    };
    for transition_time in [0.5, 1.0, 2.5] {
        let mut c = controller(params.clone(), Inputs::default());
        let start = c.outputs().medium_rad[1];
        let mut inputs = c.inputs().clone();
        let target = 1.2;
        inputs.target_rad[1] = target;
        inputs.transition_time_s[1] = transition_time;
        c.set_inputs(inputs).unwrap();
        let n = (transition_time / H).round() as usize;
        for k in 1..=n {
            c.step(H).unwrap();
            let y = c.outputs().medium_rad[1] - start;
            let eq7 = step_response(target - start, 8.0, transition_time, k as f64 * H);
            assert!(
                (y - eq7).abs() < 1e-12,
                "t = {}: y {y} vs eq. (7) {eq7}",
                k as f64 * H
            );
        }
        let share: f64 = (c.outputs().medium_rad[1] - start) / (target - start);
        assert!(
            (share - (1.0 - 9.0 * (-8.0f64).exp())).abs() < 1e-6,
            "y(T)/O = {share}"
        );
        assert_eq!((share * 1000.0).round() / 1000.0, 0.997);
    }
}

#[test]
fn a_new_target_mid_transition_continues_from_the_current_value_and_rate() {
    let params = Params {
        mu: 0.0,
        ..Params::default()
    };
    let mut c = controller(params, Inputs::default());
    let mut inputs = c.inputs().clone();
    inputs.target_rad[0] = 0.9;
    c.set_inputs(inputs.clone()).unwrap();
    run(&mut c, 0.3);
    let before = c.state().medium[0];
    assert!(before.v > 0.1, "moving: ẏ = {}", before.v);
    inputs.target_rad[0] = -0.2;
    inputs.transition_time_s[0] = 0.4;
    c.set_inputs(inputs).unwrap();
    // The state itself is untouched by the new target: y and ẏ are continuous.
    assert_eq!(c.state().medium[0], before);
    let record = run(&mut c, 2.0);
    // C¹: the first step moves y by ẏ·h plus at most ½|ÿ|h² (|ÿ| ≤ λ²·1.1 rad, λ = 20 /s): no jump.
    assert!((record[0].medium_rad[0] - before.y - before.v * H).abs() < 0.5 * 400.0 * 1.1 * H * H);
    assert!((record.last().unwrap().medium_rad[0] + 0.2).abs() < 1e-6);
}

#[test]
fn bias_compensation_subtracts_the_pitch_from_every_hip_command() {
    let pitch = 0.17;
    let inputs = Inputs {
        pitch_rad: pitch,
        ..Inputs::default()
    };
    let mut on = controller(
        Params {
            bias_compensation: true,
            ..Params::default()
        },
        inputs.clone(),
    ); // constant pitch: the filter is at rest on it
    let mut off = controller(
        Params {
            bias_compensation: false,
            ..Params::default()
        },
        inputs,
    );
    for (a, b) in run(&mut on, 2.0).iter().zip(run(&mut off, 2.0).iter()) {
        for leg in Leg::ALL {
            let (hip, knee) = (joint_index(leg, Joint::Hip), joint_index(leg, Joint::Knee));
            assert!((a.command_rad[hip] - (b.command_rad[hip] - pitch)).abs() < 1e-15);
            assert_eq!(a.command_rad[knee], b.command_rad[knee]);
        }
    }
    // The switch is tunable at run time and acts at once.
    let mut p = on.params().clone();
    p.bias_compensation = false;
    on.set_params(p).unwrap();
    assert_eq!(on.outputs().command_rad, off.outputs().command_rad);
}

#[test]
fn amplitude_adjustment_keeps_the_leg_step_length() {
    // Crouch the front legs and stretch the hind legs, then compare L·sin(A).
    let mut c = controller(Params::default(), Inputs::default());
    let l_org = leg_length(0.35, 0.38, PI / 3.0);
    let mut inputs = c.inputs().clone();
    inputs.target_rad[joint_index(Leg::LF, Joint::Knee)] = 1.6;
    inputs.target_rad[joint_index(Leg::RF, Joint::Knee)] = 1.6;
    inputs.target_rad[joint_index(Leg::LH, Joint::Knee)] = 0.7;
    inputs.target_rad[joint_index(Leg::RH, Joint::Knee)] = 0.7;
    c.set_inputs(inputs).unwrap();
    run(&mut c, 8.0);
    let r = rhythm(&run(&mut c, 3.0), 0.0);
    let a = Params::default().mu.sqrt();
    let wanted = l_org * a.sin();
    for leg in 0..LEG_COUNT {
        let l_cur = c.outputs().leg_length_m[leg];
        let step = l_cur * r.amplitude[leg].sin();
        assert!(
            (step / wanted - 1.0).abs() < 0.01,
            "leg {leg}: L·sin A = {step} vs {wanted} (L = {l_cur})"
        );
    }
    // Without adjustment the crouched legs would step 20 % shorter.
    let l_front = c.outputs().leg_length_m[0];
    assert!(l_front * a.sin() < 0.85 * wanted);
}

#[test]
fn impossible_amplitude_is_clamped_and_reported_never_nan() {
    let params = Params {
        mu: 0.25,
        amplitude_limit_rad: 0.6,
        ..Params::default()
    };
    let mut c = controller(params, Inputs::default());
    let mut inputs = c.inputs().clone();
    inputs.target_rad[joint_index(Leg::LF, Joint::Knee)] = 2.8; // a leg of 0.11 m
    c.set_inputs(inputs).unwrap();
    let mut started = false;
    for _ in 0..3000 {
        started |= c.step(H).unwrap().clamp_started[0];
        let o = c.outputs();
        assert!(
            o.command_rad
                .iter()
                .chain(o.torque_nm.iter())
                .all(|v| v.is_finite())
        );
    }
    assert!(started, "the clamp was reported");
    let o = c.outputs();
    assert!(o.amplitude_clamped[0] && !o.amplitude_clamped[2]);
    assert_eq!(o.amplitude_rad[0], 0.6);
}

#[test]
fn knee_flexes_in_swing_and_holds_its_medium_value_in_stance() {
    let mut c = controller(Params::default(), Inputs::default());
    run(&mut c, 3.0);
    let mut deepest: f64 = 0.0;
    for o in run(&mut c, 2.0) {
        for leg in Leg::ALL {
            let knee = joint_index(leg, Joint::Knee);
            let flex = o.command_rad[knee] - o.medium_rad[knee];
            if o.stance[leg as usize] {
                assert_eq!(flex, 0.0);
            } else {
                assert!((0.0..=0.35 + 1e-12).contains(&flex));
            }
            deepest = deepest.max(flex);
        }
    }
    assert!(deepest > 0.35 * 0.99, "mid-swing flexion {deepest}");
}

#[test]
fn pd_torque_tracks_the_command_and_saturates() {
    let mut c = controller(Params::default(), Inputs::default());
    run(&mut c, 1.0);
    let o = c.outputs();
    let mut inputs = c.inputs().clone();
    inputs.joint_angle_rad = o.command_rad;
    inputs.joint_velocity_rad_s = o.command_rate_rad_s;
    inputs.joint_angle_rad[0] -= 0.01; // 0.01 rad behind: kp·0.01
    inputs.joint_angle_rad[3] += 1.0; // far ahead: saturates
    c.set_inputs(inputs).unwrap();
    let o = c.outputs();
    let kp = c.params().kp;
    assert!(
        (o.torque_nm[0] - kp * 0.01).abs() < 1e-9,
        "{} vs kp·0.01 = {}",
        o.torque_nm[0],
        kp * 0.01
    );
    assert_eq!(o.torque_nm[3], -300.0);
    assert!(o.torque_nm[1].abs() < 1e-9);
}

#[test]
fn results_do_not_depend_on_the_callers_step() {
    let mut inputs = Inputs::default();
    inputs.target_rad[1] = 1.0; // a transition in progress, too
    inputs.pitch_rad = 0.05;
    let finals: Vec<Outputs> = [1e-3_f64, 5e-3, 20e-3]
        .iter()
        .map(|&h| {
            let mut c = controller(Params::default(), inputs.clone());
            for _ in 0..(10.0 / h).round() as usize {
                c.step(h).unwrap();
            }
            assert!((c.time_s() - 10.0).abs() < 1e-9);
            c.outputs()
        })
        .collect();
    for o in &finals[1..] {
        for j in 0..JOINT_COUNT {
            assert!(
                (o.command_rad[j] - finals[0].command_rad[j]).abs() < 1e-9,
                "joint {j}"
            );
            assert!(
                (o.torque_nm[j] - finals[0].torque_nm[j]).abs() < 1e-6,
                "joint {j}"
            );
        }
        for leg in 0..LEG_COUNT {
            assert!(
                (o.x[leg] - finals[0].x[leg]).abs() < 1e-9
                    && (o.z[leg] - finals[0].z[leg]).abs() < 1e-9
            );
        }
    }
}

#[test]
fn gait_transition_is_smooth_and_ends_in_the_new_gait() {
    let mut c = controller(Params::default(), Inputs::default());
    run(&mut c, 5.0);
    let steady = run(&mut c, 2.0);
    let rate = |rec: &[Outputs]| {
        rec.windows(2)
            .flat_map(|w| {
                (0..JOINT_COUNT)
                    .map(move |j| ((w[1].command_rad[j] - w[0].command_rad[j]) / H).abs())
            })
            .fold(0.0, f64::max)
    };
    let steady_rate = rate(&steady);
    let mut inputs = c.inputs().clone();
    inputs.gait = Gait::Trot;
    c.set_inputs(inputs).unwrap();
    let mut transition = vec![steady.last().unwrap().clone()];
    transition.extend(run(&mut c, 3.0));
    let transition_rate = rate(&transition);
    assert!(
        transition_rate <= 1.25 * steady_rate,
        "command rate {transition_rate} rad/s during the transition vs {steady_rate} when walking"
    );
    run(&mut c, 10.0);
    let r = rhythm(&run(&mut c, 5.0), 0.0);
    for leg in 0..LEG_COUNT {
        assert!(
            lag_error(r.lags[leg], Gait::Trot.lags()[leg]) < 0.01,
            "leg {leg}: {}",
            r.lags[leg]
        );
    }
}

#[test]
fn invalid_parameters_and_inputs_are_rejected_with_name_and_range() {
    let cases: Vec<(Params, &str)> = vec![
        (
            Params {
                mu: -0.1,
                ..Params::default()
            },
            "`mu` = -0.1 is out of its valid range [0, 1]",
        ),
        (
            Params {
                alpha: f64::NAN,
                ..Params::default()
            },
            "`alpha` = NaN",
        ),
        (
            Params {
                tc: 0.0,
                ..Params::default()
            },
            "`Tc` = 0",
        ),
        (
            Params {
                torque_limit_nm: 0.0,
                ..Params::default()
            },
            "`torqueLimit`",
        ),
        (
            Params {
                max_step_s: 1.0,
                ..Params::default()
            },
            "`maxStep`",
        ),
        (
            Params {
                mu: 0.5,
                amplitude_limit_rad: 0.5,
                ..Params::default()
            },
            "exceeds amplitudeLimit",
        ),
        (
            Params {
                alpha: 1000.0,
                max_step_s: 0.01,
                ..Params::default()
            },
            "too stiff",
        ),
        (
            Params {
                b: 5000.0,
                ..Params::default()
            },
            "too stiff",
        ),
    ];
    for (params, text) in cases {
        let e = Controller::new(params, Inputs::default())
            .expect_err("must be rejected")
            .to_string();
        assert!(e.contains(text), "{e:?} should contain {text:?}");
    }
    let e = Controller::new(
        Params::default(),
        Inputs {
            omega_stance_rad_s: 0.0,
            ..Inputs::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "`omegaStance` = 0 is out of its valid range [{}, {}] rad/s",
            ranges::OMEGA.min,
            ranges::OMEGA.max
        )
    );
    assert_eq!(Gait::from_value(7), Err(ConfigError::Gait(7)));

    // A rejected change leaves the controller as it was, and usable.
    let mut c = controller(Params::default(), Inputs::default());
    run(&mut c, 0.5);
    let snapshot = c.encode();
    let mut bad = c.inputs().clone();
    bad.target_rad[3] = f64::INFINITY;
    let e = c.set_inputs(bad).unwrap_err().to_string();
    assert!(e.contains("`RF.knee.target` = inf"), "{e}");
    assert!(
        c.set_params(Params {
            kd: -1.0,
            ..Params::default()
        })
        .is_err()
    );
    assert!(c.step(0.0).is_err() && c.step(f64::NAN).is_err());
    assert_eq!(c.encode(), snapshot);
    c.step(H).unwrap();
}

#[test]
fn state_encoding_round_trips_bit_for_bit() {
    let mut inputs = Inputs::default();
    inputs.target_rad[0] = 0.4;
    let mut a = controller(Params::default(), inputs);
    run(&mut a, 1.234);
    let mut switched = a.inputs().clone();
    switched.gait = Gait::Pace; // a gait blend in progress is state, too
    a.set_inputs(switched).unwrap();
    run(&mut a, 0.1);
    let bytes = a.encode();
    let mut b = Controller::decode(&bytes).expect("decodes");
    assert_eq!(b.encode(), bytes);
    assert!(a == b);
    for _ in 0..2000 {
        a.step(H).unwrap();
        b.step(H).unwrap();
        let (oa, ob) = (a.outputs(), b.outputs());
        for j in 0..JOINT_COUNT {
            assert_eq!(oa.command_rad[j].to_bits(), ob.command_rad[j].to_bits());
            assert_eq!(oa.torque_nm[j].to_bits(), ob.torque_nm[j].to_bits());
        }
    }

    // Damaged, truncated and foreign buffers are refused.
    let mut flipped = bytes.clone();
    flipped[100] ^= 0x01;
    assert!(matches!(
        Controller::decode(&flipped),
        Err(StateDecodeError::Frame(FrameError::Corrupt { .. }))
    ));
    assert!(matches!(
        Controller::decode(&bytes[..bytes.len() - 3]),
        Err(StateDecodeError::Frame(FrameError::Truncated { .. }))
    ));
    assert!(matches!(
        Controller::decode(b"definitely not a controller state"),
        Err(StateDecodeError::Frame(FrameError::BadMagic { .. }))
    ));
    let mut future = bytes.clone();
    future[8] = 9;
    let e = Controller::decode(&future).unwrap_err();
    assert!(
        matches!(
            e,
            StateDecodeError::Frame(FrameError::UnsupportedVersion { found: 9, .. })
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "QuadrupedCpg controller state format version 9 is not supported (this build reads 1, 2, 3, 4)"
    );
    assert!(matches!(
        Controller::decode(&[]),
        Err(StateDecodeError::Frame(FrameError::Truncated { .. }))
    ));
}

#[test]
fn the_walk_starts_without_a_jump_and_grows_to_its_amplitude() {
    let mut c = controller(Params::default(), Inputs::default());
    let posture = Inputs::default().target_rad;
    let a = Params::default().mu.sqrt();
    let o = c.outputs();
    for (j, (command, start)) in o.command_rad.iter().zip(&posture).enumerate() {
        assert!(
            (command - start).abs() <= 0.05 * a + 1e-12,
            "joint {j}: {command}"
        );
    }
    let record = run(&mut c, 7.0);
    let grown = rhythm(&record[3000..], 3.0);
    assert!(
        grown.amplitude.iter().all(|g| (g / a - 1.0).abs() < 0.02),
        "{:?}",
        grown.amplitude
    );
}

#[test]
fn the_compensated_pitch_is_the_raw_pitch_or_its_two_stage_low_pass() {
    // τ = 0: the paper's compensation, the measured pitch as it is, at once.
    let raw = Params {
        pitch_filter_time_s: 0.0,
        ..Params::default()
    };
    let mut c = controller(raw, Inputs::default());
    let mut inputs = c.inputs().clone();
    inputs.pitch_rad = 0.2;
    c.set_inputs(inputs.clone()).unwrap();
    assert_eq!(c.outputs().compensation_pitch_rad, 0.2);
    // τ > 0: a pitch step is followed as two cascaded first-order stages,
    // 1 − e^{−t/τ}(1 + t/τ), which passes the posture's slow pitch and damps
    // the stride's rocking (1 Hz: |H| = 1/(1 + (ωτ)²) = 0.22 at τ = 0.3 s).
    let tau = 0.3;
    let mut c = controller(
        Params {
            pitch_filter_time_s: tau,
            ..Params::default()
        },
        Inputs::default(),
    );
    c.set_inputs(inputs).unwrap();
    for k in 1..=1500 {
        c.step(H).unwrap();
        let t = k as f64 * H;
        let want = 0.2 * (1.0 - (-t / tau).exp() * (1.0 + t / tau));
        assert!(
            (c.outputs().compensation_pitch_rad - want).abs() < 2e-3 * 0.2,
            "t = {t}"
        );
    }
    let mut p = c.params().clone();
    p.bias_compensation = false;
    c.set_params(p).unwrap();
    assert_eq!(c.outputs().compensation_pitch_rad, 0.0);
}

#[test]
fn a_nonzero_gait_number_overrides_the_gait_enumeration() {
    let trot = Inputs {
        gait: Gait::Trot,
        ..Inputs::default()
    };
    let by_number = Inputs {
        gait: Gait::Walk,
        gait_number: 2,
        ..Inputs::default()
    };
    assert_eq!(by_number.effective_gait(), Gait::Trot);
    let mut a = controller(Params::default(), trot);
    let mut b = controller(Params::default(), by_number.clone());
    let (ra, rb) = (run(&mut a, 2.0), run(&mut b, 2.0));
    assert_eq!(ra, rb, "gaitNumber 2 runs exactly as gait = trot");
    // Back to 0: `gait` (walk) is followed again, through a smooth transition.
    let mut back = by_number;
    back.gait_number = 0;
    b.set_inputs(back).unwrap();
    assert_eq!(b.state().gait, Gait::Walk);
    assert!(b.state().network.blend < 1.0, "a gait transition started");
    // Out of range: refused by name, with the range, nothing changes.
    let bad = Inputs {
        gait_number: 5,
        ..Inputs::default()
    };
    let before = b.clone();
    let e = b.set_inputs(bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "`gaitNumber` = 5 is out of its valid range [0, 4]"
    );
    assert!(b == before);
}

/// Foot position of leg commands (contract angles), forward and down from the hip, m.
fn commanded_foot(p: &Params, hip: f64, knee: f64) -> (f64, f64) {
    let (l1, l2) = (p.thigh_length_m, p.shank_length_m);
    (
        l1 * hip.sin() + l2 * (hip - knee).sin(),
        l1 * hip.cos() + l2 * (hip - knee).cos(),
    )
}

/// Steady walk (after the start-up), the samples of leg `leg` in stance, away from
/// its switches (the oscillator's ω blends from ω_swing to ω_stance within |z| of a few % of A).
fn steady_stance(params: Params, leg: Leg) -> (Params, Vec<Outputs>) {
    let mut c = controller(params.clone(), Inputs::default());
    let record = run(&mut c, 6.0);
    let i = leg as usize;
    let stance: Vec<Outputs> = record[4000..]
        .iter()
        .filter(|o| o.stance[i] && o.z[i] > 0.1 * o.amplitude_rad[i])
        .cloned()
        .collect();
    (params, stance)
}

#[test]
fn stance_height_compensation_keeps_the_commanded_stance_foot_at_one_height() {
    let leg = Leg::LH;
    let (hip, knee) = (joint_index(leg, Joint::Hip), joint_index(leg, Joint::Knee));
    let depth_spread = |params: Params| {
        let (p, stance) = steady_stance(params, leg);
        let d: Vec<f64> = stance
            .iter()
            .map(|o| commanded_foot(&p, o.command_rad[hip], o.command_rad[knee]).1)
            .collect();
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        hi - lo
    };
    let paper = depth_spread(Params::default());
    let compensated = depth_spread(Params {
        stance_height_compensation: true,
        ..Params::default()
    });
    // The paper's held knee: the foot rises by L(cos φ0 − cos(φ0 ± A)), 5–9 mm.
    assert!(paper > 0.004, "{paper}");
    assert!(compensated < 1e-9, "{compensated}");
}

#[test]
fn constant_speed_sweep_moves_the_stance_foot_back_at_one_speed() {
    let leg = Leg::RF;
    let (hip, knee) = (joint_index(leg, Joint::Hip), joint_index(leg, Joint::Knee));
    // Speed of the commanded foot along x relative to the hip, over the middle and the ends of the stance.
    let speed_ratio = |params: Params| {
        let (p, stance) = steady_stance(params, leg);
        let v: Vec<f64> = stance
            .windows(2)
            .map(|w| {
                let a = commanded_foot(&p, w[0].command_rad[hip], w[0].command_rad[knee]).0;
                let b = commanded_foot(&p, w[1].command_rad[hip], w[1].command_rad[knee]).0;
                (b - a) / H
            })
            .filter(|v| v.abs() < 10.0) // across a gap between two stances
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                (a.min(s.abs()), b.max(s.abs()))
            });
        hi / lo
    };
    let paper = speed_ratio(Params {
        stance_height_compensation: true,
        ..Params::default()
    });
    let constant = speed_ratio(Params {
        stance_height_compensation: true,
        constant_speed_sweep: true,
        ..Params::default()
    });
    // A cosine sweep is slow at the AEP and PEP and fast at mid-stance.
    assert!(paper > 3.0, "{paper}");
    assert!(constant < 1.05, "{constant}");
}

#[test]
fn constant_speed_sweep_keeps_the_command_continuous_and_the_paper_extremes() {
    let run_hip = |params: Params| {
        let mut c = controller(params, Inputs::default());
        let hip = joint_index(Leg::LF, Joint::Hip);
        run(&mut c, 6.0)[3000..]
            .iter()
            .map(|o| (o.command_rad[hip], o.command_rate_rad_s[hip]))
            .collect::<Vec<_>>()
    };
    let constant = run_hip(Params {
        constant_speed_sweep: true,
        ..Params::default()
    });
    let paper = run_hip(Params::default());
    let steps = |r: &[(f64, f64)]| {
        r.windows(2)
            .map(|w| (w[1].0 - w[0].0).abs())
            .fold(0.0, f64::max)
    };
    let extremes = |r: &[(f64, f64)]| {
        r.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v.0), b.max(v.0))
            })
    };
    // The angle moves by no more per 1 ms than the paper's fastest swing allows
    // (the cubic swing overshoots a little), and the sweep spans the same AEP and PEP.
    assert!(
        steps(&constant) < 1.5 * steps(&paper),
        "{} vs {}",
        steps(&constant),
        steps(&paper)
    );
    let (c, p) = (extremes(&constant), extremes(&paper));
    assert!(
        (c.1 - p.1).abs() < 0.01 && (c.0 - p.0).abs() < 0.03,
        "{c:?} vs {p:?}"
    );
    // The rate: the stance's constant speed on both sides of a switch; within the
    // oscillator's few-ms ω blend it changes by at most twice the stance rate.
    let stance_rate = 2.0 * 0.15f64.sin() * 0.15f64.cos() * (4.0 * PI / 3.0) / PI;
    let max_rate_step = constant
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .fold(0.0, f64::max);
    assert!(
        max_rate_step < 2.0 * stance_rate,
        "{max_rate_step} vs {stance_rate}"
    );
}
