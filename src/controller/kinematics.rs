//! Leg geometry and the hip motion amplitude adjustment, eq. (8).

/// Hip-to-foot distance of a two-segment leg with knee flexion `knee` (rad):
/// L = √(l1² + l2² + 2·l1·l2·cos knee), m. A straight leg (knee = 0) has
/// L = l1 + l2.
#[must_use]
#[inline]
pub fn leg_length(thigh_m: f64, shank_m: f64, knee_rad: f64) -> f64 {
    (thigh_m * thigh_m + shank_m * shank_m + 2.0 * thigh_m * shank_m * knee_rad.cos())
        .max(0.0)
        .sqrt()
}

/// The knee flexion that gives the leg length `length_m`: the inverse of
/// [`leg_length`] on knee ∈ [0, π]. `None` when the length cannot be reached.
#[must_use]
pub fn knee_for_length(thigh_m: f64, shank_m: f64, length_m: f64) -> Option<f64> {
    let c =
        (length_m * length_m - thigh_m * thigh_m - shank_m * shank_m) / (2.0 * thigh_m * shank_m);
    (-1.0..=1.0).contains(&c).then(|| c.acos())
}

/// The result of eq. (8) for one leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdjustedAmplitude {
    /// √μ_ic, rad.
    pub amplitude_rad: f64,
    /// Whether the amplitude was limited: L_org·sin√μ > L_cur·sin(limit), so
    /// eq. (8) could not keep the leg step length (its arcsin may even be undefined).
    pub clamped: bool,
}

/// Eq. (8): √μ_ic = arcsin((L_org / L_cur)·sin √μ), the hip amplitude that
/// keeps the leg step length L·sin(A) of the initial posture when the leg
/// length is now `l_cur_m`. Limited to `limit_rad` (≤ π/2), never NaN.
#[must_use]
pub fn adjusted_amplitude(
    amplitude_rad: f64,
    l_org_m: f64,
    l_cur_m: f64,
    limit_rad: f64,
) -> AdjustedAmplitude {
    adjusted_amplitude_of_sines(
        amplitude_rad.sin(),
        l_org_m,
        l_cur_m,
        limit_rad,
        limit_rad.sin(),
    )
}

/// [`adjusted_amplitude`] from sin √μ and sin(limit), for a caller that
/// evaluates eq. (8) every substep with the same √μ and limit: the same bits.
#[must_use]
pub fn adjusted_amplitude_of_sines(
    sin_amplitude: f64,
    l_org_m: f64,
    l_cur_m: f64,
    limit_rad: f64,
    sin_limit: f64,
) -> AdjustedAmplitude {
    let wanted = l_org_m * sin_amplitude;
    let reachable = l_cur_m * sin_limit;
    if wanted > reachable || l_cur_m <= 0.0 {
        AdjustedAmplitude {
            amplitude_rad: limit_rad,
            clamped: true,
        }
    } else {
        AdjustedAmplitude {
            amplitude_rad: (wanted / l_cur_m).asin(),
            clamped: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_3;

    #[test]
    fn paper_posture_is_0_632_m() {
        let l = leg_length(0.35, 0.38, FRAC_PI_3);
        assert!((l - 0.632).abs() < 5e-4, "{l}");
        let k = knee_for_length(0.35, 0.38, l).unwrap();
        assert!((k - FRAC_PI_3).abs() < 1e-12);
        assert_eq!(knee_for_length(0.35, 0.38, 0.8), None);
    }

    #[test]
    fn eq_8_keeps_step_length_and_clamps() {
        let a = adjusted_amplitude(0.2, 0.632, 0.5, 1.0);
        assert!(!a.clamped);
        assert!((0.5 * a.amplitude_rad.sin() - 0.632 * 0.2f64.sin()).abs() < 1e-12);
        let c = adjusted_amplitude(0.8, 0.7, 0.1, 1.0);
        assert!(c.clamped && c.amplitude_rad == 1.0);
    }
}
