//! Reflexes beyond the paper, each switchable and off by default: the
//! roll-levelling leg-length reflex, the touch-down searching reflex and the
//! posture-pitch compensation (pure functions; wired into
//! [`super::Controller::outputs`] and the substep).
//!
//! All three come from the walking study on a non-sticky (tensile-free) foot
//! contact (`docs/walking.md`, "Why the paper CPG needs the glue"; the study's
//! record is at commit 5df4154, `docs/walking-study.md`), which prototyped them
//! in the Python master:
//!
//! - **Levelling** (a vestibular leg-length reflex; the paper has no roll
//!   feedback). Per leg i with hip at y_i (+hipHalfWidth left, − right), the
//!   foot target is lowered by e_i = w_i·clip(−k·roll·y_i, ±limit), m: with the
//!   left side up (roll > 0) the left legs (y > 0) get e < 0 (foot raised, leg
//!   shorter) and the right legs e > 0 (foot lowered, leg longer), which rolls
//!   the trunk back to level. w_i follows the commanded stance,
//!   dw_i/dt = (stance_i − w_i)/blendTime (stance_i = 1 when z_i > 0), so that a
//!   swing foot is never pushed down and the commands stay continuous.
//! - **Touch-down search**: while a leg is in commanded stance, in the first
//!   half of it (the hip sweep ahead of its medium value, x_i > 0) and its
//!   foot force is below searchForce, its foot reaches down at searchSpeed, up
//!   to searchDepth; the reach is held while loaded and in the second half of
//!   the stance, and released in swing, ds_i/dt = −s_i/releaseTime. With
//!   searchHoldTime > 0 a held reach also returns, ds_i/dt = −s_i/holdTime: the
//!   stance legs' common reach lifts the trunk by as much, and every landing
//!   foot, commanded at the unreached height, then finds the ground that much
//!   lower and reaches again, so without it nothing brings the common reach
//!   back (a ratchet: the crouched trunk rode 13 mm above its plan). The study's
//!   recommended form ("touch-down search only": 76–87 % of the stance loaded,
//!   7–16 mm slip). With no force connected (all 0) every stance searches to
//!   the cap: intended.
//! - **Posture pitch**: the raw pitch in the bias compensation is a positive
//!   pitch-surge loop on a non-sticky contact, and its low-pass causes posture
//!   setbacks; the pitch that the medium values of eq. (6) imply on level
//!   ground is what the compensation is for. pitch_ff = atan2(z_H − z_F,
//!   2·hipHalfLength), z_F and z_H the mean foot heights (up positive, < 0)
//!   below the front and hind hips, −(l1 cos m_hip + l2 cos(m_hip − m_knee)).
//!   Front legs shorter (crouched) ⇒ z_F > z_H ⇒ pitch_ff < 0: nose down, as the
//!   contract's measured pitch (nose up positive) of such a robot on level
//!   ground, tan θ = (D_F − D_H)/(2·hipHalfLength) with D = −z the depths.
//!
//! Both leg-length offsets are realised by the leg's inverse kinematics
//! ([`super::stance::offset_correction`]). Angles in the contract's
//! convention (see [`super::stance`]), lengths in m.

use super::transition::MediumValue;
use super::{Joint, LEG_COUNT, Leg, joint_index};

/// y_i: the lateral position of the hip of `leg`, m (+ left, − right).
#[must_use]
pub fn hip_y(leg: Leg, hip_half_width_m: f64) -> f64 {
    if leg.is_left() {
        hip_half_width_m
    } else {
        -hip_half_width_m
    }
}

/// x_i: the longitudinal position of the hip of `leg`, m (+ front, − hind).
#[must_use]
pub fn hip_x(leg: Leg, hip_half_length_m: f64) -> f64 {
    if leg.is_front() {
        hip_half_length_m
    } else {
        -hip_half_length_m
    }
}

/// The trunk's tilt the levelling reflex acts on, rad: the roll (left side up
/// positive) and the pitch error (nose up positive, against the posture's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tilt {
    pub roll_rad: f64,
    /// The roll the reflex holds the trunk at: 0, or the sway's lean.
    pub roll_reference_rad: f64,
    pub pitch_rad: f64,
}

/// The levelling reflex's gains on roll·y and pitch·x, dimensionless (1 levels
/// the hips fully).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevellingGains {
    pub roll: f64,
    pub pitch: f64,
}

/// The sway's roll reference ([`super::params::Params::sway_roll_rad`]): the trunk
/// leans away from the swinging legs, so that the COG moves toward the support
/// triangle's side before and while a leg swings. A leg sagittal in the trunk's
/// frame tilts with it: rolling the trunk by θ (left side up positive) over
/// feet that stay put shifts it by about H·θ toward the low side, H the hip
/// height (0.6 m: 0.03 rad ≈ 2 cm).
///
/// Per leg, g_i = (1 − z_i/r_i)/2, r_i = |(x_i, z_i)|: 0 at mid-stance, ½ at
/// the lift-off and the touch-down, 1 at mid-swing, so the lean starts in the
/// late stance, before the leg lifts. roll_ref = θ·clip(Σ ℓ_i·g_i, ±1) with
/// ℓ_i = +1 for the left legs (a left leg swinging rolls the left side up, the
/// trunk to the right) and −1 for the right. In a trot the diagonal legs cancel:
/// no lean. rad.
///
/// `lead` = (sin δ, cos δ) advances the window by the oscillator angle δ:
/// g_i = (1 − sin(φ_i + δ))/2 with (x, z) = r·(cos φ, sin φ); δ = π/2 puts the
/// largest lean at the lift-off and none at the touch-down, so that a landing
/// leg does not meet a raised side.
#[must_use]
pub fn sway_roll(sway_rad: f64, lead: (f64, f64), oscillators: &[(f64, f64); LEG_COUNT]) -> f64 {
    let (sin_d, cos_d) = lead;
    let mut sum = 0.0;
    for (leg, &(x, z)) in Leg::ALL.iter().zip(oscillators) {
        let r = x.hypot(z);
        let g = if r > 1e-12 {
            0.5 * (1.0 - (z * cos_d + x * sin_d) / r)
        } else {
            0.5
        };
        sum += if leg.is_left() { g } else { -g };
    }
    sway_rad * sum.clamp(-1.0, 1.0)
}

/// The levelling reflex's offset before its weight:
/// clip(ref·y − k_roll·(roll − ref)·y − k_pitch·pitch·x, ±limit), m, positive =
/// foot lowered (leg lengthened), ref the roll reference (0 without the sway).
/// The high side's legs shorten, the low side's lengthen.
#[must_use]
pub fn levelling_offset(
    tilt: Tilt,
    hip_y_m: f64,
    hip_x_m: f64,
    gains: LevellingGains,
    limit_m: f64,
) -> f64 {
    // The lean itself (roll_ref·y: the left legs longer for a left side up)
    // and the feedback on the roll's error against it.
    let roll_error = tilt.roll_rad - tilt.roll_reference_rad;
    (tilt.roll_reference_rad * hip_y_m
        - gains.roll * roll_error * hip_y_m
        - gains.pitch * tilt.pitch_rad * hip_x_m)
        .clamp(-limit_m, limit_m)
}

/// The touch-down search's law: how fast and how far it reaches, and how it lets go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchLaw {
    /// Speed of the reach, m/s.
    pub speed_m_s: f64,
    /// Largest reach, m.
    pub depth_m: f64,
    /// Time constant of the release in swing, s (> 0).
    pub release_time_s: f64,
    /// Time constant of the return of a held reach, s; 0: held as reached.
    pub hold_time_s: f64,
}

/// One step of the search: its length and what the release and the return leave of a reach over it,
/// e^{−h/releaseTime} and e^{−h/holdTime} (1 when held as reached), computed once for every leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchStep {
    /// The step, s.
    pub h: f64,
    /// e^{−h/releaseTime}.
    pub release: f64,
    /// e^{−h/holdTime}, or 1.
    pub hold: f64,
}

impl SearchLaw {
    /// The factors of a step of `h` seconds.
    #[must_use]
    pub fn step(&self, h: f64) -> SearchStep {
        SearchStep {
            h,
            release: (-h / self.release_time_s).exp(),
            hold: if self.hold_time_s > 0.0 {
                (-h / self.hold_time_s).exp()
            } else {
                1.0
            },
        }
    }
}

/// What the touch-down search does now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Search {
    /// First half of the stance, unloaded: reach down.
    Reach,
    /// Loaded, or in the second half of the stance: hold the reach.
    Hold,
    /// Swing: release the reach.
    Release,
}

impl Search {
    /// The search of a leg in commanded stance or not, with its hip sweep
    /// ahead of its medium value or not, and its foot force vs the threshold.
    #[must_use]
    pub fn of(stance: bool, ahead: bool, force_n: f64, threshold_n: f64) -> Self {
        if !stance {
            Self::Release
        } else if ahead && force_n < threshold_n {
            Self::Reach
        } else {
            Self::Hold
        }
    }

    /// ds/dt for the reach `s_m`, m/s.
    #[must_use]
    pub fn rate(self, s_m: f64, law: &SearchLaw) -> f64 {
        match self {
            Self::Reach if s_m < law.depth_m => law.speed_m_s,
            Self::Reach => 0.0,
            Self::Hold if law.hold_time_s > 0.0 => -s_m / law.hold_time_s,
            Self::Hold => 0.0,
            Self::Release => -s_m / law.release_time_s,
        }
    }

    /// The reach after the step `step` in this state (exact: linear growth capped
    /// at the depth, or the exponential release or return).
    #[must_use]
    pub fn advanced(self, s_m: f64, law: &SearchLaw, step: &SearchStep) -> f64 {
        match self {
            Self::Reach if s_m < law.depth_m => (s_m + law.speed_m_s * step.h).min(law.depth_m),
            Self::Reach => s_m,
            Self::Hold if law.hold_time_s > 0.0 => s_m * step.hold,
            Self::Hold => s_m,
            Self::Release => s_m * step.release,
        }
    }
}

/// A pitch and its rate, rad and rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pitch {
    pub pitch_rad: f64,
    pub rate_rad_s: f64,
}

/// The posture pitch that the medium values imply on level ground (see the
/// module documentation), and its rate from the medium values' rates.
#[must_use]
pub fn posture_pitch(
    thigh_m: f64,
    shank_m: f64,
    medium: &[MediumValue; 2 * LEG_COUNT],
    hip_half_length_m: f64,
) -> Pitch {
    // Foot height below the hip (up positive) and its rate, per leg.
    let height = |leg: Leg| {
        let a = medium[joint_index(leg, Joint::Hip)];
        let k = medium[joint_index(leg, Joint::Knee)];
        let b = a.y - k.y;
        (
            -(thigh_m * a.y.cos() + shank_m * b.cos()),
            thigh_m * a.y.sin() * a.v + shank_m * b.sin() * (a.v - k.v),
        )
    };
    let mean = |p: Leg, q: Leg| {
        let (a, b) = (height(p), height(q));
        (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1))
    };
    let (zf, zf_rate) = mean(Leg::LF, Leg::RF);
    let (zh, zh_rate) = mean(Leg::LH, Leg::RH);
    let (n, n_rate) = (zh - zf, zh_rate - zf_rate);
    let m = 2.0 * hip_half_length_m;
    Pitch {
        pitch_rad: n.atan2(m),
        rate_rad_s: m * n_rate / (m * m + n * n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_3, FRAC_PI_6};

    #[test]
    fn levelling_lengthens_the_low_side_and_is_limited() {
        // Left side up: the left legs shorten (foot raised), the right ones lengthen.
        let roll = |r: f64| Tilt {
            roll_rad: r,
            roll_reference_rad: 0.0,
            pitch_rad: 0.0,
        };
        let k = LevellingGains {
            roll: 1.0,
            pitch: 1.0,
        };
        let (y, x) = (hip_y(Leg::LF, 0.3), hip_x(Leg::LF, 0.45));
        assert!(levelling_offset(roll(0.05), y, x, k, 0.03) < 0.0);
        assert!(
            levelling_offset(
                roll(0.05),
                hip_y(Leg::RH, 0.3),
                hip_x(Leg::RH, 0.45),
                k,
                0.03
            ) > 0.0
        );
        assert!((levelling_offset(roll(0.05), y, x, k, 0.03) + 0.015).abs() < 1e-15);
        assert_eq!(levelling_offset(roll(0.5), y, x, k, 0.03), -0.03);
        assert_eq!(levelling_offset(roll(-0.5), y, x, k, 0.03), 0.03);
    }

    #[test]
    fn the_sway_leans_away_from_a_swinging_leg_and_not_in_a_trot() {
        let stance = (0.0, 0.15); // mid-stance: g = 0
        let swing = (0.0, -0.15); // mid-swing: g = 1
        let lift_off = (-0.15, 0.0); // g = 1/2
        // LF swings, the others at mid-stance: left side up (roll > 0), by the full sway.
        assert_eq!(
            sway_roll(0.03, (0.0, 1.0), &[swing, stance, stance, stance]),
            0.03
        );
        // RF swings: the right side up.
        assert_eq!(
            sway_roll(0.03, (0.0, 1.0), &[stance, swing, stance, stance]),
            -0.03
        );
        // RF about to lift off: half the lean already.
        assert!(
            (sway_roll(0.03, (0.0, 1.0), &[stance, lift_off, stance, stance]) + 0.015).abs()
                < 1e-15
        );
        // A trot's diagonal pair (LF + RH) cancels.
        assert_eq!(
            sway_roll(0.03, (0.0, 1.0), &[swing, stance, stance, swing]),
            0.0
        );
        // Clipped to the sway's amplitude; 0 when off.
        assert_eq!(
            sway_roll(0.03, (0.0, 1.0), &[swing, stance, swing, stance]),
            0.03
        );
        assert_eq!(
            sway_roll(0.0, (0.0, 1.0), &[swing, stance, stance, stance]),
            0.0
        );
        // Led by a quarter turn: the full lean at the lift-off, none at the touch-down.
        let touch_down = (0.15, 0.0);
        // (The others at mid-stance weigh 1/2 each then, and cancel but for one half.)
        let led = |lf| sway_roll(0.03, (1.0, 0.0), &[lf, stance, stance, stance]);
        assert!((led(lift_off) - 0.015).abs() < 1e-15);
        assert!((led(touch_down) + 0.015).abs() < 1e-15);
    }

    #[test]
    fn pitch_levelling_shortens_the_high_end_and_is_off_at_zero_gain() {
        // Nose up: the front legs shorten, the hind ones lengthen, by k·pitch·x.
        let nose_up = Tilt {
            roll_rad: 0.0,
            roll_reference_rad: 0.0,
            pitch_rad: 0.02,
        };
        let k = LevellingGains {
            roll: 1.0,
            pitch: 0.5,
        };
        let front = levelling_offset(nose_up, 0.3, hip_x(Leg::LF, 0.45), k, 0.03);
        let hind = levelling_offset(nose_up, -0.3, hip_x(Leg::RH, 0.45), k, 0.03);
        assert!((front + 0.5 * 0.02 * 0.45).abs() < 1e-15, "{front}");
        assert!((hind - 0.5 * 0.02 * 0.45).abs() < 1e-15, "{hind}");
        let roll_only = LevellingGains { pitch: 0.0, ..k };
        assert_eq!(levelling_offset(nose_up, 0.3, 0.45, roll_only, 0.03), 0.0);
    }

    #[test]
    fn a_roll_reference_is_held_by_its_lean_and_corrected_by_the_feedback() {
        let k = LevellingGains {
            roll: 1.0,
            pitch: 0.0,
        };
        let at = |roll: f64| Tilt {
            roll_rad: roll,
            roll_reference_rad: 0.02,
            pitch_rad: 0.0,
        };
        let (left, right) = (hip_y(Leg::LF, 0.3), hip_y(Leg::RF, 0.3));
        // At the reference: the lean only, left legs 6 mm longer, right 6 mm shorter.
        assert!((levelling_offset(at(0.02), left, 0.45, k, 0.03) - 0.006).abs() < 1e-15);
        assert!((levelling_offset(at(0.02), right, 0.45, k, 0.03) + 0.006).abs() < 1e-15);
        // Still level: the feedback doubles the lean.
        assert!((levelling_offset(at(0.0), left, 0.45, k, 0.03) - 0.012).abs() < 1e-15);
    }

    #[test]
    fn the_search_reaches_holds_and_releases() {
        assert_eq!(Search::of(true, true, 0.0, 20.0), Search::Reach);
        assert_eq!(Search::of(true, true, 20.0, 20.0), Search::Hold);
        assert_eq!(Search::of(true, false, 0.0, 20.0), Search::Hold);
        assert_eq!(Search::of(false, true, 0.0, 20.0), Search::Release);
        let law = SearchLaw {
            speed_m_s: 0.15,
            depth_m: 0.025,
            release_time_s: 0.06,
            hold_time_s: 0.0,
        };
        let r = Search::Reach;
        assert_eq!(r.advanced(0.024, &law, &law.step(0.01)), 0.025);
        assert_eq!(r.rate(0.025, &law), 0.0);
        assert_eq!(r.rate(0.01, &law), 0.15);
        // held as reached, released in swing
        assert_eq!(Search::Hold.advanced(0.02, &law, &law.step(0.1)), 0.02);
        assert_eq!(Search::Hold.rate(0.02, &law), 0.0);
        let swing = Search::Release.advanced(0.02, &law, &law.step(0.06));
        assert!((swing - 0.02 / std::f64::consts::E).abs() < 1e-15);
    }

    #[test]
    fn a_held_reach_returns_over_the_hold_time_and_its_rate_is_the_derivative() {
        let law = SearchLaw {
            speed_m_s: 0.15,
            depth_m: 0.025,
            release_time_s: 0.06,
            hold_time_s: 0.4,
        };
        let s = Search::Hold.advanced(0.02, &law, &law.step(0.4));
        assert!((s - 0.02 / std::f64::consts::E).abs() < 1e-15);
        let h = 1e-7;
        let d = (Search::Hold.advanced(0.02, &law, &law.step(h)) - 0.02) / h;
        assert!((d - Search::Hold.rate(0.02, &law)).abs() < 1e-6, "{d}");
        // the reach and the swing's release are as without it
        assert_eq!(Search::Reach.advanced(0.024, &law, &law.step(0.01)), 0.025);
        assert_eq!(Search::Release.rate(0.02, &law), -0.02 / 0.06);
    }

    #[test]
    fn the_posture_pitch_is_nose_down_for_bent_front_legs_and_its_rate_is_the_derivative() {
        let (l1, l2) = (0.35, 0.38);
        let at = |t: f64| {
            let mut m = [MediumValue::at_rest(0.0); 8];
            for leg in Leg::ALL {
                let front = matches!(leg, Leg::LF | Leg::RF);
                let bend = if front { 0.4 * t } else { 0.0 };
                m[joint_index(leg, Joint::Hip)] = MediumValue {
                    y: FRAC_PI_6 + 0.5 * bend,
                    v: if front { 0.2 } else { 0.0 },
                };
                m[joint_index(leg, Joint::Knee)] = MediumValue {
                    y: FRAC_PI_3 + bend,
                    v: if front { 0.4 } else { 0.0 },
                };
            }
            m
        };
        assert_eq!(posture_pitch(l1, l2, &at(0.0), 0.45).pitch_rad, 0.0);
        let p = posture_pitch(l1, l2, &at(1.0), 0.45);
        assert!(p.pitch_rad < -0.05, "{p:?}");
        let h = 1e-6;
        let d = (posture_pitch(l1, l2, &at(1.0 + h), 0.45).pitch_rad
            - posture_pitch(l1, l2, &at(1.0 - h), 0.45).pitch_rad)
            / (2.0 * h);
        assert!((d - p.rate_rad_s).abs() < 1e-8, "{d} vs {p:?}");
    }
}
