//! Stance-height compensation: the knee and hip corrections that keep a foot
//! at its mid-stance height over the whole hip sweep (an addition beyond the
//! paper, switched by `stanceHeightCompensation`).
//!
//! With the knee held at its medium value (the paper's "knee fixed in the
//! stance phase"), the leg rotates about the hip as a rod of length L: a foot
//! at a sweep angle φ from its mid-stance direction is L·(cos φ₀ − cos φ)
//! higher than at mid-stance, L·(1 − cos A) ≈ 7 mm at A = 0.15 rad. Section
//! III-B of the paper names this height difference between the AEP and the
//! PEP as the cause of bumps, and notes that it could be removed by computing
//! a knee compensation angle in real time. This module does that, by the
//! leg's inverse kinematics, in the spirit of eq. (8): the leg length that puts
//! the foot at the mid-stance height D = L_med·cos φ₀ is L' = D / cos φ, its
//! knee k' from [`knee_for_length`], and the hip turns by γ(k') − γ(k_med) so
//! the hip–foot line keeps the direction φ the CPG asks for (γ: the angle
//! between the thigh and the hip–foot line).
//!
//! Angles in the contract's convention (hip from the trunk's downward normal,
//! positive forward; knee flexion positive), lengths in m.

use super::kinematics::{knee_for_length, leg_length};

/// A leg's joint commands and their rates, rad and rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegCommand {
    pub hip_rad: f64,
    pub hip_rate_rad_s: f64,
    pub knee_rad: f64,
    pub knee_rate_rad_s: f64,
}

/// The leg's sweep about the hip as the CPG and eq. (6) command it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    /// y of eq. (6) for the hip and its rate, rad, rad/s.
    pub hip_medium_rad: f64,
    pub hip_medium_rate_rad_s: f64,
    /// y of eq. (6) for the knee and its rate, rad, rad/s.
    pub knee_medium_rad: f64,
    pub knee_medium_rate_rad_s: f64,
    /// The hip oscillation x and its rate, rad, rad/s.
    pub oscillation_rad: f64,
    pub oscillation_rate_rad_s: f64,
}

/// γ(k): the angle between the thigh and the hip–foot line of a leg with knee
/// flexion k, rad; and its derivative dγ/dk.
#[must_use]
fn thigh_to_leg_angle(thigh_m: f64, shank_m: f64, knee_rad: f64) -> (f64, f64) {
    let (s, c) = knee_rad.sin_cos();
    let gamma = (shank_m * s).atan2(thigh_m + shank_m * c);
    let l2 = thigh_m * thigh_m + shank_m * shank_m + 2.0 * thigh_m * shank_m * c;
    let dgamma = if l2 > 0.0 {
        shank_m * (shank_m + thigh_m * c) / l2
    } else {
        0.0
    };
    (gamma, dgamma)
}

/// The hip and knee corrections (added to the uncompensated commands hip =
/// y_hip + x − pitch and knee = y_knee + swing flexion) that keep the foot at
/// its mid-stance height: returns (Δhip, Δhip rate, Δknee, Δknee rate). The
/// height is kept about the trunk's frame turned by the bias compensation's
/// pitch, so in the world when the compensation is on. A leg length beyond
/// reach (a straight leg) is clamped to the straight leg: the correction is
/// then partial, never NaN.
#[must_use]
pub fn height_correction(thigh_m: f64, shank_m: f64, sweep: &Sweep) -> LegCommand {
    let (l1, l2) = (thigh_m, shank_m);
    let km = sweep.knee_medium_rad;
    let km_rate = sweep.knee_medium_rate_rad_s;
    let (gamma_m, dgamma_m) = thigh_to_leg_angle(l1, l2, km);
    let len_m = leg_length(l1, l2, km);
    let len_m_rate = if len_m > 0.0 {
        -l1 * l2 * km.sin() * km_rate / len_m
    } else {
        0.0
    };
    // Mid-stance direction of the hip–foot line, and the foot's height below the hip there.
    let phi0 = sweep.hip_medium_rad - gamma_m;
    let phi0_rate = sweep.hip_medium_rate_rad_s - dgamma_m * km_rate;
    let (s0, c0) = phi0.sin_cos();
    let depth = len_m * c0;
    let depth_rate = len_m_rate * c0 - len_m * s0 * phi0_rate;
    // The direction the CPG asks for now, and the leg length that keeps the depth.
    let phi = phi0 + sweep.oscillation_rad;
    let phi_rate = phi0_rate + sweep.oscillation_rate_rad_s;
    let (s, c) = phi.sin_cos();
    let mut len = depth / c;
    let mut len_rate = (depth_rate * c + depth * s * phi_rate) / (c * c);
    let straight = l1 + l2;
    if len >= straight {
        len = straight;
        len_rate = 0.0;
    }
    let knee = knee_for_length(l1, l2, len).unwrap_or(0.0);
    let sk = knee.sin();
    let knee_rate = if sk > 1e-9 {
        -len * len_rate / (l1 * l2 * sk)
    } else {
        0.0
    };
    let (gamma, dgamma) = thigh_to_leg_angle(l1, l2, knee);
    LegCommand {
        hip_rad: gamma - gamma_m,
        hip_rate_rad_s: dgamma * knee_rate - dgamma_m * km_rate,
        knee_rad: knee - km,
        knee_rate_rad_s: knee_rate - km_rate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_3, FRAC_PI_6};

    const L1: f64 = 0.35;
    const L2: f64 = 0.38;

    /// Foot position below and ahead of the hip for contract angles (x forward, d down).
    fn foot(hip: f64, knee: f64) -> (f64, f64) {
        (
            L1 * hip.sin() + L2 * (hip - knee).sin(),
            L1 * hip.cos() + L2 * (hip - knee).cos(),
        )
    }

    fn sweep(x: f64, x_rate: f64) -> Sweep {
        Sweep {
            hip_medium_rad: FRAC_PI_6,
            hip_medium_rate_rad_s: 0.0,
            knee_medium_rad: FRAC_PI_3,
            knee_medium_rate_rad_s: 0.0,
            oscillation_rad: x,
            oscillation_rate_rad_s: x_rate,
        }
    }

    #[test]
    fn the_foot_stays_at_mid_stance_height_and_keeps_its_direction() {
        let (_, d0) = foot(FRAC_PI_6, FRAC_PI_3);
        for &x in &[-0.2, -0.15, -0.05, 0.0, 0.1, 0.15, 0.2] {
            let c = height_correction(L1, L2, &sweep(x, 0.0));
            let (hip, knee) = (FRAC_PI_6 + x + c.hip_rad, FRAC_PI_3 + c.knee_rad);
            let (fx, fd) = foot(hip, knee);
            assert!((fd - d0).abs() < 1e-12, "x = {x}: depth {fd} vs {d0}");
            // Uncompensated: the foot would be higher by about L(1 − cos x).
            let (ux, ud) = foot(FRAC_PI_6 + x, FRAC_PI_3);
            assert!(x == 0.0 || ud < d0 - 1e-5);
            // Same direction of the hip–foot line as uncompensated.
            assert!((fx.atan2(fd) - ux.atan2(ud)).abs() < 1e-12, "x = {x}");
        }
        let c = height_correction(L1, L2, &sweep(0.0, 0.0));
        assert!(c.hip_rad.abs() < 1e-15 && c.knee_rad.abs() < 1e-15);
    }

    #[test]
    fn at_the_extremes_the_knee_extends_by_the_height_the_rod_would_lose() {
        // Uncompensated, the foot at sweep angle φ0 ± A is L(cos φ0 − cos(φ0 ± A))
        // higher than at mid-stance: 4.9 mm in front and 9.3 mm behind at
        // A = 0.15 rad (the paper's posture has its foot 1.5 cm behind the hip,
        // φ0 = −0.024 rad); the knee extends to make up for it.
        let (fx0, d0) = foot(FRAC_PI_6, FRAC_PI_3);
        let (len, phi0) = (fx0.hypot(d0), fx0.atan2(d0));
        for &a in &[0.15, -0.15] {
            let c = height_correction(L1, L2, &sweep(a, 0.0));
            assert!(c.knee_rad < -0.01, "{c:?}");
            let (_, ud) = foot(FRAC_PI_6 + a, FRAC_PI_3);
            let lost = len * (phi0.cos() - (phi0 + a).cos());
            assert!((d0 - ud - lost).abs() < 1e-12, "{} vs {lost}", d0 - ud);
            assert!(lost > 0.004 && lost < 0.01, "{lost}");
        }
    }

    #[test]
    fn rates_are_the_time_derivatives() {
        // Sweep with medium values moving too (a posture transition while walking).
        let at = |t: f64| Sweep {
            hip_medium_rad: FRAC_PI_6 + 0.3 * t,
            hip_medium_rate_rad_s: 0.3,
            knee_medium_rad: FRAC_PI_3 + 0.5 * t,
            knee_medium_rate_rad_s: 0.5,
            oscillation_rad: 0.15 * (3.0 * t).sin(),
            oscillation_rate_rad_s: 0.45 * (3.0 * t).cos(),
        };
        let h = 1e-6;
        for &t in &[0.0, 0.2, 0.5, 0.9] {
            let (a, b) = (
                height_correction(L1, L2, &at(t - h)),
                height_correction(L1, L2, &at(t + h)),
            );
            let c = height_correction(L1, L2, &at(t));
            let dh = (b.hip_rad - a.hip_rad) / (2.0 * h);
            let dk = (b.knee_rad - a.knee_rad) / (2.0 * h);
            assert!(
                (dh - c.hip_rate_rad_s).abs() < 1e-6,
                "t {t}: {dh} vs {}",
                c.hip_rate_rad_s
            );
            assert!(
                (dk - c.knee_rate_rad_s).abs() < 1e-6,
                "t {t}: {dk} vs {}",
                c.knee_rate_rad_s
            );
        }
    }

    #[test]
    fn an_unreachable_depth_is_clamped_to_a_straight_leg() {
        let s = Sweep {
            knee_medium_rad: 0.02,
            ..sweep(0.6, 1.0)
        };
        let c = height_correction(L1, L2, &s);
        assert!(c.knee_rad.is_finite() && c.hip_rad.is_finite());
        // acos near 1 is good to about √ε: the leg is straight within 1e-7 rad
        assert!((s.knee_medium_rad + c.knee_rad).abs() < 1e-7);
        assert_eq!(c.knee_rate_rad_s, -s.knee_medium_rate_rad_s);
    }
}
