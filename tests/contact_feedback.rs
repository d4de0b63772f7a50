//! The contact feedback (Righetti & Ijspeert 2008, `src/controller/feedback.rs`):
//! a loaded leg is held at lift-off, an unloaded one goes on; a swing leg
//! waits at touch-down for its foot's load, at most `maxHoldTime`; an early
//! contact speeds the swing into stance; bad values are refused by name.

use quadruped_cpg::{Controller, Inputs, Leg, Params};

const H: f64 = 1e-3;
const LF: usize = Leg::LF as usize;
const LOAD: f64 = 200.0;

fn feedback_params() -> Params {
    Params {
        contact_feedback: true,
        max_hold_time_s: 0.3,
        ..Params::default()
    }
}

fn z(c: &Controller) -> f64 {
    c.outputs().z[LF]
}

/// Steps until `done` holds (at most `limit` s); the time taken, s.
fn step_until(c: &mut Controller, limit: f64, done: impl Fn(&Controller) -> bool) -> f64 {
    let mut t = 0.0;
    while !done(c) {
        assert!(t < limit, "not reached within {limit} s");
        c.step(H).unwrap();
        t += H;
    }
    t
}

fn with_force(c: &mut Controller, force: f64) {
    let mut i = c.inputs().clone();
    i.foot_force_n[LF] = force;
    c.set_inputs(i).unwrap();
}

/// A walk with feedback on, run to LF's late stance (z > 0, x < 0, near lift-off).
fn in_late_stance() -> Controller {
    let mut c = Controller::new(feedback_params(), Inputs::default()).unwrap();
    c.step(3.0).unwrap();
    step_until(&mut c, 2.0, |c| {
        let o = c.outputs();
        o.z[LF] > 0.0 && o.x[LF] < 0.0 && o.z[LF] < 0.3 * o.amplitude_rad[LF]
    });
    c
}

#[test]
fn a_loaded_stance_leg_is_held_at_lift_off_an_unloaded_one_goes_on() {
    let mut unloaded = in_late_stance();
    let mut loaded = unloaded.clone();
    with_force(&mut loaded, LOAD);
    let lift_off = step_until(&mut unloaded, 1.0, |c| z(c) < 0.0);
    assert!(lift_off < 0.2, "the unloaded leg lifts off at its time");
    step_until(&mut loaded, 1.0, |c| c.outputs().held[LF]);
    for _ in 0..295 {
        loaded.step(H).unwrap();
        let o = loaded.outputs();
        assert!(o.held[LF] && o.stance[LF], "held in stance while loaded");
    }
    // Released after maxHoldTime (0.3 s), it goes on into swing.
    let released = step_until(&mut loaded, 0.2, |c| z(c) < 0.0);
    assert!(released <= 0.01, "released after {} s", 0.295 + released);

    // Unloaded during the hold: it goes on at once.
    let mut c = in_late_stance();
    with_force(&mut c, LOAD);
    step_until(&mut c, 1.0, |c| c.outputs().held[LF]);
    c.step(0.05).unwrap();
    with_force(&mut c, 0.0);
    c.step(2.0 * H).unwrap();
    assert!(!c.outputs().held[LF]);
    step_until(&mut c, 0.05, |c| z(c) < 0.0);
}

/// A walk with feedback on, no force ever measured, run to LF's mid-stance
/// after 3 s, then (if `armed`) LF's foot loaded for 10 ms (in mid-stance
/// that changes nothing but arms the touch-down hold), then run to LF's late
/// swing (z < 0, x > 0).
fn in_late_swing(armed: bool) -> Controller {
    let mut c = Controller::new(feedback_params(), Inputs::default()).unwrap();
    c.step(3.0).unwrap();
    step_until(&mut c, 2.0, |c| {
        let o = c.outputs();
        o.z[LF] > 0.5 * o.amplitude_rad[LF] && o.x[LF] > 0.0
    });
    with_force(&mut c, if armed { LOAD } else { 0.0 });
    c.step(0.01).unwrap();
    with_force(&mut c, 0.0);
    step_until(&mut c, 2.0, |c| {
        let o = c.outputs();
        o.z[LF] < 0.0 && o.x[LF] > 0.0 && o.z[LF] > -0.5 * o.amplitude_rad[LF]
    });
    c
}

#[test]
fn a_swing_leg_waits_for_touch_down_at_most_max_hold_time() {
    let mut free = in_late_swing(false);
    let mut waiting = in_late_swing(true);
    assert_eq!(
        free.outputs().z,
        waiting.outputs().z,
        "the same walk so far"
    );
    let t_free = step_until(&mut free, 1.0, |c| z(c) >= 0.0);
    let t_wait = step_until(&mut waiting, 1.0, |c| z(c) >= 0.0);
    assert!(
        (t_wait - t_free - 0.3).abs() <= 3.0 * H,
        "touch-down {t_free} s without load ever measured (not held), {t_wait} s when armed: held maxHoldTime"
    );

    // Loaded early (in the second half of swing): stance comes sooner.
    let mut early = in_late_swing(true);
    with_force(&mut early, LOAD);
    let t_early = step_until(&mut early, 1.0, |c| z(c) >= 0.0);
    assert!(
        t_early < 0.8 * t_free,
        "early contact: stance after {t_early} s, {t_free} s without"
    );
}

#[test]
fn feedback_values_out_of_range_are_refused_with_name_and_range() {
    let mut c = Controller::new(feedback_params(), Inputs::default()).unwrap();
    let before = c.clone();
    let mut i = c.inputs().clone();
    i.foot_force_n[Leg::RH as usize] = -1.0;
    assert_eq!(
        c.set_inputs(i).unwrap_err().to_string(),
        "`RH.footForce` = -1 is out of its valid range [0, 10000] N"
    );
    assert!(c == before);
    for (p, name) in [
        (
            Params {
                load_threshold_n: f64::NAN,
                ..feedback_params()
            },
            "`loadThreshold` = NaN is out of its valid range [0, 10000] N",
        ),
        (
            Params {
                max_hold_time_s: 11.0,
                ..feedback_params()
            },
            "`maxHoldTime` = 11 is out of its valid range [0, 10] s",
        ),
        (
            Params {
                touchdown_rate_rad_s: -2.0,
                ..feedback_params()
            },
            "`touchdownRate` = -2 is out of its valid range [0, 100] rad/s",
        ),
    ] {
        assert_eq!(c.set_params(p).unwrap_err().to_string(), name);
    }
    assert!(c == before);
}

#[test]
fn the_feedback_state_round_trips_through_the_codec() {
    let mut c = in_late_stance();
    with_force(&mut c, LOAD);
    step_until(&mut c, 1.0, |c| c.outputs().held[LF]);
    c.step(0.05).unwrap();
    let mut d = Controller::decode(&c.encode()).unwrap();
    assert!(d == c && d.state().contact[LF].held);
    for _ in 0..400 {
        c.step(H).unwrap();
        d.step(H).unwrap();
        assert_eq!(c.outputs(), d.outputs());
    }
}

mod common;

/// Through the FMI functions: a bad foot force is refused and nothing
/// changes; the switch is tunable between steps; `<leg>.held` shows a hold.
#[test]
fn the_fmu_refuses_bad_forces_and_shows_holds() {
    use common::*;
    let f = Fmu::instantiate("feedback");
    assert_eq!(f.setup(), fmi2Status_fmi2OK);
    assert_eq!(f.enter(), fmi2Status_fmi2OK);
    assert_eq!(f.exit(), fmi2Status_fmi2OK);
    let force = vr("LF.footForce");
    let before = f.serialize();
    assert_eq!(f.set_real(&[force], &[-5.0]), fmi2Status_fmi2Error);
    assert_eq!(f.set_real(&[force], &[f64::NAN]), fmi2Status_fmi2Error);
    assert_eq!(f.serialize(), before, "nothing applied");
    assert_eq!(
        f.set_boolean(&[vr("contactFeedback")], &[1]),
        fmi2Status_fmi2OK
    );
    assert_eq!(f.set_real(&[force], &[LOAD]), fmi2Status_fmi2OK);
    let held = vr("LF.held");
    let mut seen = false;
    for k in 0..3000 {
        assert_eq!(f.step(k as f64 * H, H), fmi2Status_fmi2OK);
        let mut v = [0];
        assert_eq!(
            unsafe { fmi2GetBoolean(f.c, &held, 1, v.as_mut_ptr()) },
            fmi2Status_fmi2OK
        );
        seen |= v[0] == 1;
    }
    assert!(seen, "an always loaded LF is held at its lift-offs");
}
