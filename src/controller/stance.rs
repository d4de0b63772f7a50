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
//! [`constant_speed_sweep`] is the second half of the stance geometry: the
//! paper's hip sweep x is the oscillator's own coordinate, a cosine of its
//! phase, so a foot moves slowly near the AEP and PEP and π/2 times faster than
//! the mean at mid-stance; with a duty factor of 0.75 three stance feet at
//! different phases ask the trunk for different speeds, and some must slide.
//! The constant-speed sweep moves every stance foot back at the same, constant
//! speed (tan of the sweep linear in the oscillator's phase), and shapes the
//! swing as a cubic that leaves and lands at the stance's rate.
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

/// The leg at its medium values, which both corrections start from: γ of the
/// knee medium value and dγ/dk, the leg length and its rate, and the
/// mid-stance direction φ₀ of the hip–foot line and its rate.
struct MediumLeg {
    gamma_m: f64,
    dgamma_m: f64,
    len_m: f64,
    len_m_rate: f64,
    phi0: f64,
    phi0_rate: f64,
}

impl MediumLeg {
    fn of(l1: f64, l2: f64, sweep: &Sweep) -> Self {
        let km = sweep.knee_medium_rad;
        let km_rate = sweep.knee_medium_rate_rad_s;
        let (gamma_m, dgamma_m) = thigh_to_leg_angle(l1, l2, km);
        let len_m = leg_length(l1, l2, km);
        let len_m_rate = if len_m > 0.0 {
            -l1 * l2 * km.sin() * km_rate / len_m
        } else {
            0.0
        };
        Self {
            gamma_m,
            dgamma_m,
            len_m,
            len_m_rate,
            phi0: sweep.hip_medium_rad - gamma_m,
            phi0_rate: sweep.hip_medium_rate_rad_s - dgamma_m * km_rate,
        }
    }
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
    let MediumLeg {
        gamma_m,
        dgamma_m,
        len_m,
        len_m_rate,
        phi0,
        phi0_rate,
    } = MediumLeg::of(l1, l2, sweep);
    let km = sweep.knee_medium_rad;
    let km_rate = sweep.knee_medium_rate_rad_s;
    // The foot's height below the hip at mid-stance.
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

/// The hip and knee corrections (added to the uncompensated commands, as
/// those of [`height_correction`]) that put the foot `depth_offset_m` deeper
/// below the hip than it would be without them, at the same horizontal
/// position: the leg-length reflexes of [`super::reflex`] (levelling and
/// touch-down search) realised by the leg's inverse kinematics, as the walking
/// study's prototype did (foot target x_i, z_i − e_i, then IK).
///
/// The foot the offset starts from is the uncompensated one (hip–foot line at
/// the direction φ the CPG asks for, leg length from the knee medium value:
/// depth L_med·cos φ, ahead L_med·sin φ) or, with `keep_mid_stance_depth`
/// (`stanceHeightCompensation` on), the foot of [`height_correction`] (depth
/// L_med·cos φ₀ at mid-stance, at the direction φ). With a zero offset the
/// latter is [`height_correction`]'s command up to rounding. Rates are
/// analytic: `depth_offset_rate_m_s` is the offset's time derivative. A foot
/// beyond reach is clamped to the straight (or fully folded) leg, never NaN.
#[must_use]
pub fn offset_correction(
    thigh_m: f64,
    shank_m: f64,
    sweep: &Sweep,
    keep_mid_stance_depth: bool,
    depth_offset_m: f64,
    depth_offset_rate_m_s: f64,
) -> LegCommand {
    let (l1, l2) = (thigh_m, shank_m);
    let MediumLeg {
        gamma_m,
        dgamma_m,
        len_m,
        len_m_rate,
        phi0,
        phi0_rate,
    } = MediumLeg::of(l1, l2, sweep);
    let km = sweep.knee_medium_rad;
    let km_rate = sweep.knee_medium_rate_rad_s;
    let phi = phi0 + sweep.oscillation_rad;
    let phi_rate = phi0_rate + sweep.oscillation_rate_rad_s;
    let (s, c) = phi.sin_cos();
    // The foot before the offset: ahead `fx`, below `fd`, and their rates.
    let (fx, fx_rate, fd, fd_rate) = if keep_mid_stance_depth {
        let (s0, c0) = phi0.sin_cos();
        let d = len_m * c0;
        let d_rate = len_m_rate * c0 - len_m * s0 * phi0_rate;
        let t = s / c;
        let t_rate = phi_rate / (c * c);
        (d * t, d_rate * t + d * t_rate, d, d_rate)
    } else {
        (
            len_m * s,
            len_m_rate * s + len_m * c * phi_rate,
            len_m * c,
            len_m_rate * c - len_m * s * phi_rate,
        )
    };
    let fd = fd + depth_offset_m;
    let fd_rate = fd_rate + depth_offset_rate_m_s;
    let r2 = fx * fx + fd * fd;
    let mut len = r2.sqrt();
    let (psi, psi_rate, mut len_rate) = if r2 > 0.0 {
        (
            fx.atan2(fd),
            (fd * fx_rate - fx * fd_rate) / r2,
            (fx * fx_rate + fd * fd_rate) / len,
        )
    } else {
        (phi, phi_rate, 0.0)
    };
    let (longest, shortest) = (l1 + l2, (l1 - l2).abs());
    if len >= longest {
        len = longest;
        len_rate = 0.0;
    } else if len <= shortest {
        len = shortest;
        len_rate = 0.0;
    }
    let knee = knee_for_length(l1, l2, len).unwrap_or(if len >= longest {
        0.0
    } else {
        std::f64::consts::PI
    });
    let sk = knee.sin();
    let knee_rate = if sk > 1e-9 {
        -len * len_rate / (l1 * l2 * sk)
    } else {
        0.0
    };
    let (gamma, dgamma) = thigh_to_leg_angle(l1, l2, knee);
    LegCommand {
        hip_rad: (psi - phi) + (gamma - gamma_m),
        hip_rate_rad_s: (psi_rate - phi_rate) + dgamma * knee_rate - dgamma_m * km_rate,
        knee_rad: knee - km,
        knee_rate_rad_s: knee_rate - km_rate,
    }
}

/// The swing-lift gain and its derivative with respect to the knee's medium
/// value: g(k) = (sin k0 / L0) / (sin k / L(k)), limited to [0, 2].
///
/// A knee flexion δ lifts the foot by about |dL/dk|·δ = l1·l2·sin k / L · δ,
/// which grows as the leg bends: at the traversal's crouch (k = 2.373 rad) a
/// fixed kneeSwing of 0.35 rad lifts a foot 12 cm against 7 cm in the paper's
/// posture (k0 = π/3). Scaling the flexion by g keeps the lift of the initial
/// posture `knee0_rad`, in the spirit of eq. (8), which keeps the step length.
#[must_use]
pub fn swing_lift_gain(thigh_m: f64, shank_m: f64, knee0_rad: f64, knee_rad: f64) -> (f64, f64) {
    let lift = |k: f64| {
        let l = leg_length(thigh_m, shank_m, k);
        (k.sin() / l, l)
    };
    let (lift0, _) = lift(knee0_rad);
    let (lift_k, l) = lift(knee_rad);
    const MAX_GAIN: f64 = 2.0;
    if lift_k <= lift0 / MAX_GAIN {
        return (MAX_GAIN, 0.0);
    }
    // d(sin k / L)/dk = (cos k·L − sin k·dL/dk)/L², dL/dk = −l1·l2·sin k / L.
    let dl = -thigh_m * shank_m * knee_rad.sin() / l;
    let dlift = (knee_rad.cos() * l - knee_rad.sin() * dl) / (l * l);
    (lift0 / lift_k, -lift0 * dlift / (lift_k * lift_k))
}

/// A hip sweep angle and its rate, rad and rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepAngle {
    pub angle_rad: f64,
    pub rate_rad_s: f64,
}

/// The constant-speed hip sweep for an oscillator at (x, z) moving at
/// (ẋ, ż) (eqs. 1–5; z > 0 stance), in place of the paper's x.
///
/// With θ = atan2(z, x) the oscillator's phase (0 at the AEP, π at the PEP,
/// advancing at about ω_stance in stance and ω_swing in swing) and r = √(x²+z²)
/// its amplitude:
/// - stance (θ ∈ [0, π]): sweep = atan(tan(r)·u), u = 1 − 2θ/π, so that the
///   foot's position D·tan(sweep) under a hip at height D moves linearly in
///   time from the AEP to the PEP;
/// - swing (θ ∈ [π, 2π]): the cubic Hermite from −r to +r in σ = θ/π − 1 whose
///   end rates equal the stance's (−2·sin r·cos r·ω_stance/ω_swing per unit σ),
///   so that the steady rates on both sides of a switch are equal. Within the
///   few milliseconds in which eq. (3) blends ω from ω_swing to ω_stance the
///   rate changes by at most about the stance rate (tests/controller.rs).
///
/// At the AEP and PEP the sweep is ±r, as the paper's; at r = 0 it is 0.
#[must_use]
pub fn constant_speed_sweep(
    x: f64,
    z: f64,
    x_rate: f64,
    z_rate: f64,
    omega_stance_rad_s: f64,
    omega_swing_rad_s: f64,
) -> SweepAngle {
    use std::f64::consts::{PI, TAU};
    let r2 = x * x + z * z;
    if r2 <= 0.0 {
        return SweepAngle {
            angle_rad: 0.0,
            rate_rad_s: 0.0,
        };
    }
    let r = r2.sqrt();
    let r_rate = (x * x_rate + z * z_rate) / r;
    let theta = z.atan2(x).rem_euclid(TAU);
    let theta_rate = (x * z_rate - z * x_rate) / r2;
    let (sr, cr) = r.sin_cos();
    if theta <= PI {
        let tr = sr / cr;
        let u = 1.0 - 2.0 * theta / PI;
        let u_rate = -2.0 * theta_rate / PI;
        let w = tr * u;
        let sec2 = 1.0 / (cr * cr);
        SweepAngle {
            angle_rad: w.atan(),
            rate_rad_s: (tr * u_rate + u * sec2 * r_rate) / (1.0 + w * w),
        }
    } else {
        let s = theta / PI - 1.0;
        let s_rate = theta_rate / PI;
        let ratio = omega_stance_rad_s / omega_swing_rad_s;
        let m = -2.0 * sr * cr * ratio;
        let m_r = -2.0 * (cr * cr - sr * sr) * ratio; // dm/dr
        let (s2, s3) = (s * s, s * s * s);
        // Hermite basis: p = h00·(−r) + h10·m + h01·r + h11·m.
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h1 = (s3 - 2.0 * s2 + s) + (s3 - s2);
        let dh00 = 6.0 * s2 - 6.0 * s;
        let dh01 = -6.0 * s2 + 6.0 * s;
        let dh1 = (3.0 * s2 - 4.0 * s + 1.0) + (3.0 * s2 - 2.0 * s);
        let angle = r * (h01 - h00) + m * h1;
        let d_ds = r * (dh01 - dh00) + m * dh1;
        let d_dr = (h01 - h00) + m_r * h1;
        SweepAngle {
            angle_rad: angle,
            rate_rad_s: d_ds * s_rate + d_dr * r_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_3, FRAC_PI_6, PI};

    /// An oscillator on its limit cycle at phase θ: (x, z, ẋ, ż) with θ̇ = ω.
    fn on_cycle(a: f64, theta: f64, omega: f64) -> (f64, f64, f64, f64) {
        let (s, c) = theta.sin_cos();
        (a * c, a * s, -a * s * omega, a * c * omega)
    }

    #[test]
    fn the_stance_foot_moves_at_constant_speed_and_the_swing_lands_at_its_rate() {
        let (a, w_st, w_sw) = (0.15, 4.0 * PI / 3.0, 4.0 * PI);
        let depth = 0.632;
        // Stance: the foot's x = D·tan(sweep) falls linearly with the phase.
        let mut speeds = vec![];
        for k in 0..=20 {
            let theta = PI * f64::from(k) / 20.0;
            let (x, z, xd, zd) = on_cycle(a, theta, w_st);
            let sw = constant_speed_sweep(x, z, xd, zd, w_st, w_sw);
            let foot_x = depth * sw.angle_rad.tan();
            let expected = depth * a.tan() * (1.0 - 2.0 * theta / PI);
            assert!(
                (foot_x - expected).abs() < 1e-12,
                "θ {theta}: {foot_x} vs {expected}"
            );
            speeds.push(depth * sw.rate_rad_s / sw.angle_rad.cos().powi(2));
        }
        let v0 = speeds[0];
        assert!(speeds.iter().all(|v| (v - v0).abs() < 1e-9), "{speeds:?}");
        assert!(
            (v0 + depth * a.tan() * 2.0 * w_st / PI).abs() < 1e-9,
            "{v0}"
        );
        // At the switches the swing's value and rate meet the stance's
        // (the stance side at ω_stance, the swing side at ω_swing).
        for (theta, w_before, w_after) in [(PI, w_st, w_sw), (2.0 * PI, w_sw, w_st)] {
            let (x, z, xd, zd) = on_cycle(a, theta - 1e-9, w_before);
            let before = constant_speed_sweep(x, z, xd, zd, w_st, w_sw);
            let (x, z, xd, zd) = on_cycle(a, theta + 1e-9, w_after);
            let after = constant_speed_sweep(x, z, xd, zd, w_st, w_sw);
            assert!(
                (before.angle_rad - after.angle_rad).abs() < 1e-7,
                "θ {theta}: {before:?} {after:?}"
            );
            assert!(
                (before.rate_rad_s - after.rate_rad_s).abs() < 1e-6,
                "θ {theta}: {before:?} {after:?}"
            );
        }
        // The extremes are the paper's.
        let (x, z, xd, zd) = on_cycle(a, 0.0, w_st);
        assert!((constant_speed_sweep(x, z, xd, zd, w_st, w_sw).angle_rad - a).abs() < 1e-12);
    }

    #[test]
    fn sweep_rates_are_the_time_derivatives() {
        // A growing oscillator (start-up) through stance and swing.
        let (w_st, w_sw) = (4.0 * PI / 3.0, 4.0 * PI);
        let state = |t: f64| {
            let a = 0.05 + 0.1 * t;
            let theta = 1.3 * t * PI;
            let (s, c) = theta.sin_cos();
            let theta_rate = 1.3 * PI;
            (
                a * c,
                a * s,
                0.1 * c - a * s * theta_rate,
                0.1 * s + a * c * theta_rate,
            )
        };
        let h = 1e-7;
        for &t in &[0.1, 0.3, 0.55, 0.9, 1.2, 1.45] {
            let f = |t: f64| {
                let (x, z, xd, zd) = state(t);
                constant_speed_sweep(x, z, xd, zd, w_st, w_sw)
            };
            let d = (f(t + h).angle_rad - f(t - h).angle_rad) / (2.0 * h);
            assert!(
                (d - f(t).rate_rad_s).abs() < 1e-5,
                "t {t}: {d} vs {}",
                f(t).rate_rad_s
            );
        }
    }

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
    fn the_offset_lowers_the_foot_at_the_same_x() {
        for &keep in &[false, true] {
            for &x in &[-0.15, 0.0, 0.1] {
                let base = if keep {
                    let c = height_correction(L1, L2, &sweep(x, 0.0));
                    foot(FRAC_PI_6 + x + c.hip_rad, FRAC_PI_3 + c.knee_rad)
                } else {
                    foot(FRAC_PI_6 + x, FRAC_PI_3)
                };
                for &e in &[-0.03, 0.0, 0.025, 0.055] {
                    let c = offset_correction(L1, L2, &sweep(x, 0.0), keep, e, 0.0);
                    let (fx, fd) = foot(FRAC_PI_6 + x + c.hip_rad, FRAC_PI_3 + c.knee_rad);
                    assert!(
                        (fx - base.0).abs() < 1e-12,
                        "x {x} e {e}: {fx} vs {}",
                        base.0
                    );
                    assert!((fd - base.1 - e).abs() < 1e-12, "x {x} e {e}: {fd}");
                }
            }
        }
        // No offset, no compensation: no correction.
        let c = offset_correction(L1, L2, &sweep(0.12, 0.3), false, 0.0, 0.0);
        assert!(c.hip_rad.abs() < 1e-14 && c.knee_rad.abs() < 1e-14, "{c:?}");
        assert!(c.hip_rate_rad_s.abs() < 1e-12 && c.knee_rate_rad_s.abs() < 1e-12);
    }

    #[test]
    fn offset_correction_rates_are_the_time_derivatives() {
        let at = |t: f64| Sweep {
            hip_medium_rad: FRAC_PI_6 + 0.3 * t,
            hip_medium_rate_rad_s: 0.3,
            knee_medium_rad: FRAC_PI_3 + 0.5 * t,
            knee_medium_rate_rad_s: 0.5,
            oscillation_rad: 0.15 * (3.0 * t).sin(),
            oscillation_rate_rad_s: 0.45 * (3.0 * t).cos(),
        };
        let offset = |t: f64| (0.02 * (5.0 * t).sin(), 0.1 * (5.0 * t).cos());
        let h = 1e-6;
        for &keep in &[false, true] {
            for &t in &[0.0, 0.2, 0.5, 0.9] {
                let f = |t: f64| {
                    let (e, de) = offset(t);
                    offset_correction(L1, L2, &at(t), keep, e, de)
                };
                let (a, b, c) = (f(t - h), f(t + h), f(t));
                let dh = (b.hip_rad - a.hip_rad) / (2.0 * h);
                let dk = (b.knee_rad - a.knee_rad) / (2.0 * h);
                assert!((dh - c.hip_rate_rad_s).abs() < 1e-6, "t {t}: {dh} vs {c:?}");
                assert!(
                    (dk - c.knee_rate_rad_s).abs() < 1e-6,
                    "t {t}: {dk} vs {c:?}"
                );
            }
        }
    }

    #[test]
    fn with_no_offset_the_mid_stance_depth_is_height_corrections() {
        for &x in &[-0.2, -0.05, 0.0, 0.15] {
            let a = height_correction(L1, L2, &sweep(x, 0.4));
            let b = offset_correction(L1, L2, &sweep(x, 0.4), true, 0.0, 0.0);
            assert!((a.hip_rad - b.hip_rad).abs() < 1e-12, "{a:?} {b:?}");
            assert!((a.knee_rad - b.knee_rad).abs() < 1e-12, "{a:?} {b:?}");
            assert!((a.hip_rate_rad_s - b.hip_rate_rad_s).abs() < 1e-9);
            assert!((a.knee_rate_rad_s - b.knee_rate_rad_s).abs() < 1e-9);
        }
    }

    #[test]
    fn the_scaled_swing_flexion_lifts_a_crouched_foot_as_high_as_a_standing_one() {
        let depth = |hip: f64, knee: f64| foot(hip, knee).1;
        let lift = |knee: f64, flex: f64| {
            // hip at the medium that keeps the foot under the hip, as the planner's crouch
            let hip = super::thigh_to_leg_angle(L1, L2, knee).0;
            depth(hip, knee) - depth(hip, knee + flex)
        };
        let standing = lift(FRAC_PI_3, 0.35);
        let (g, _) = swing_lift_gain(L1, L2, FRAC_PI_3, 2.373);
        let crouched_fixed = lift(2.373, 0.35);
        let crouched_scaled = lift(2.373, 0.35 * g);
        assert!(
            crouched_fixed > 1.5 * standing,
            "{crouched_fixed} vs {standing}"
        );
        assert!(
            (crouched_scaled - standing).abs() < 0.2 * standing,
            "{crouched_scaled} vs {standing}"
        );
        assert!((swing_lift_gain(L1, L2, FRAC_PI_3, FRAC_PI_3).0 - 1.0).abs() < 1e-15);
        // the derivative
        let h = 1e-6;
        let d = (swing_lift_gain(L1, L2, FRAC_PI_3, 2.0 + h).0
            - swing_lift_gain(L1, L2, FRAC_PI_3, 2.0 - h).0)
            / (2.0 * h);
        assert!((d - swing_lift_gain(L1, L2, FRAC_PI_3, 2.0).1).abs() < 1e-6);
        // a nearly straight leg is limited
        assert_eq!(swing_lift_gain(L1, L2, FRAC_PI_3, 0.01).0, 2.0);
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
