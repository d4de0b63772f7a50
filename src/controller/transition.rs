//! Rhythmic medium value transition, eq. (6): the modified VITE model
//!
//! ```text
//! ÿ = (T_c/T)² (O − y) − 2 (T_c/T) ẏ
//! ```
//!
//! a critically damped system of natural rate λ = T_c/T. It is integrated by
//! its closed form, exact for any step: with e = y − O,
//!
//! ```text
//! e(t) = (e₀ + (v₀ + λe₀) t) e^{−λt},   ẏ(t) = (v₀ − λ(v₀ + λe₀) t) e^{−λt}.
//! ```
//!
//! From rest at y = 0 this is eq. (7) as corrected in DESIGN.md,
//! y = O(1 − e^{−λt}(1 + λt)), which at t = T gives O(1 − e^{−T_c}(1 + T_c)),
//! 0.997·O for T_c = 8. A change of O or T at any time continues from the
//! current y and ẏ: the trajectory stays C¹.

/// One joint's medium value y (rad) and its rate ẏ (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MediumValue {
    pub y: f64,
    pub v: f64,
}

impl MediumValue {
    /// At rest at `y`.
    #[must_use]
    pub const fn at_rest(y: f64) -> Self {
        Self { y, v: 0.0 }
    }

    /// The exact state after `h` seconds toward `target` with transition time
    /// `transition_time` (s) and system constant `tc`; `decay` must be
    /// e^{−λh} with λ = tc/transition_time (see [`decay`]), passed in so that a
    /// caller can reuse it across steps.
    #[must_use]
    #[inline]
    pub fn advanced(self, target: f64, lambda: f64, h: f64, decay: f64) -> Self {
        let e0 = self.y - target;
        let c = self.v + lambda * e0;
        Self {
            y: target + (e0 + c * h) * decay,
            v: (self.v - lambda * c * h) * decay,
        }
    }
}

/// λ = T_c / T, the natural rate of eq. (6), 1/s.
#[must_use]
#[inline]
pub fn rate(tc: f64, transition_time: f64) -> f64 {
    tc / transition_time
}

/// e^{−λh}.
#[must_use]
#[inline]
pub fn decay(lambda: f64, h: f64) -> f64 {
    (-lambda * h).exp()
}

/// Eq. (7), corrected: the response from rest at 0 to a step of size `target`
/// at t = 0, after `t` seconds.
#[must_use]
pub fn step_response(target: f64, tc: f64, transition_time: f64, t: f64) -> f64 {
    let lt = rate(tc, transition_time) * t;
    target * (1.0 - (-lt).exp() * (1.0 + lt))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_satisfies_eq_6() {
        // Central differences of the closed form against the right-hand side of eq. (6).
        let (tc, tt, target) = (8.0, 2.0, 0.7);
        let lambda = rate(tc, tt);
        let m0 = MediumValue { y: -0.3, v: 0.4 };
        let at = |t: f64| m0.advanced(target, lambda, t, decay(lambda, t));
        for t in [0.1, 0.5, 1.3] {
            let d = 1e-5;
            let acc = (at(t + d).v - at(t - d).v) / (2.0 * d);
            let vel = (at(t + d).y - at(t - d).y) / (2.0 * d);
            let m = at(t);
            let rhs = lambda * lambda * (target - m.y) - 2.0 * lambda * m.v;
            assert!((acc - rhs).abs() < 1e-6, "t={t}: ÿ {acc} vs {rhs}");
            assert!((vel - m.v).abs() < 1e-6);
        }
    }
}
