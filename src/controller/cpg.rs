//! The central pattern generator: four coupled Hopf oscillators, eqs. (1)–(5).
//!
//! Each leg i has a state q_i = (x_i, z_i). x_i drives the hip; z_i > 0 is
//! stance and z_i < 0 swing (eq. 3 with the DESIGN errata). The printed eq. (2)
//! has a typo; the oscillator implemented is Righetti & Ijspeert's:
//!
//! ```text
//! ẋ_i = α(μ_i − r_i²) x_i − ω_i z_i + Σ_j K (s_ij (R(θ_ij) q_j)_x − x_i)
//! ż_i = α(μ_i − r_i²) z_i + ω_i x_i + Σ_j K (s_ij (R(θ_ij) q_j)_z − z_i)
//! ```
//!
//! The paper's coupling, eqs. (4)–(5), is the `K·R(θ_ij)q_j` part. Alone it
//! inflates the amplitude to k√μ with k = √(1 + 3K/(αμ)) at synchrony, a
//! factor the paper leaves to experiment. Here it is compensated exactly: the
//! `−K q_i` terms are the paper's equations with μ_i lowered by 3K/α, and
//! s_ij = √μ_i/√μ_j rescales the neighbour to this leg's own amplitude. At
//! the phase-locked state every coupling term vanishes, so the amplitude is
//! √μ_i as asked, whatever K, and legs with different amplitudes (eq. 8,
//! steering) do not pull each other's amplitudes.

use nalgebra::{Matrix2, Rotation2, Vector2};
use std::f64::consts::{PI, TAU};

use super::feedback::Gate;
use super::{Gait, LEG_COUNT};

/// Logistic function 1/(1 + e^{−s}) in a form that never overflows.
#[must_use]
#[inline]
pub fn logistic(s: f64) -> f64 {
    if s >= 0.0 {
        1.0 / (1.0 + (-s).exp())
    } else {
        let e = s.exp();
        e / (1.0 + e)
    }
}

/// Eq. (3): ω = ω_stance/(e^{−bz} + 1) + ω_swing/(e^{bz} + 1), written as
/// ω_swing + (ω_stance − ω_swing)·σ(bz), which is the same and cannot overflow.
#[must_use]
#[inline]
pub fn frequency(z: f64, b: f64, omega_swing: f64, omega_stance: f64) -> f64 {
    omega_swing + (omega_stance - omega_swing) * logistic(b * z)
}

/// Period T = π/ω_swing + π/ω_stance of the oscillation for large b, s.
#[must_use]
pub fn period(omega_swing: f64, omega_stance: f64) -> f64 {
    PI / omega_swing + PI / omega_stance
}

/// The phase angle (x = r cos φ, z = r sin φ) that a leg lagging `lag` of a
/// cycle behind a leg at φ = 0 (its hip maximum) has, for large b: stance
/// (0 < φ < π) at ω_stance, swing at ω_swing.
#[must_use]
pub fn lagging_phase(lag: f64, omega_swing: f64, omega_stance: f64) -> f64 {
    let t_swing = PI / omega_swing;
    let tau = lag.rem_euclid(1.0) * period(omega_swing, omega_stance);
    if tau <= t_swing {
        TAU - omega_swing * tau
    } else {
        PI - omega_stance * (tau - t_swing)
    }
}

/// The map between an oscillator's angle φ (x = r cos φ, z = r sin φ) and its
/// time phase ψ = 2π·t/T, the fraction of the period elapsed since its hip
/// maximum (φ = 0), for large b: stance (0 ≤ φ < π) runs at ω_stance, swing at
/// ω_swing. Both angles in radians, any real input, results in [0, 2π).
#[derive(Clone, Copy, Debug)]
pub struct PhaseMap {
    stance_scale: f64,
    swing_scale: f64,
    psi_at_pi: f64,
}

impl PhaseMap {
    #[must_use]
    pub fn new(omega_swing: f64, omega_stance: f64) -> Self {
        let t = period(omega_swing, omega_stance);
        Self {
            stance_scale: TAU / (t * omega_stance),
            swing_scale: TAU / (t * omega_swing),
            psi_at_pi: TAU * (PI / omega_stance) / t,
        }
    }

    /// Ψ(φ): time phase of angle φ.
    #[must_use]
    #[inline]
    pub fn time_phase(&self, phi: f64) -> f64 {
        let phi = wrap_positive(phi);
        if phi <= PI {
            phi * self.stance_scale
        } else {
            self.psi_at_pi + (phi - PI) * self.swing_scale
        }
    }

    /// Φ(ψ): angle of time phase ψ, the inverse of [`PhaseMap::time_phase`].
    #[must_use]
    #[inline]
    pub fn angle(&self, psi: f64) -> f64 {
        let psi = wrap_positive(psi);
        if psi <= self.psi_at_pi {
            psi / self.stance_scale
        } else {
            PI + (psi - self.psi_at_pi) / self.swing_scale
        }
    }
}

/// `a` brought into [0, 2π). Cheaper than `rem_euclid` (an `fmod`) for the
/// angles met here, which are within a few turns of the interval.
#[must_use]
#[inline]
fn wrap_positive(mut a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    // Far from [0, 2π) (only a damaged state gets there), subtracting 2π
    // would take forever or change nothing: reduce first.
    if !(-4.0 * TAU..4.0 * TAU).contains(&a) {
        a = a.rem_euclid(TAU);
    }
    while a >= TAU {
        a -= TAU;
    }
    while a < 0.0 {
        a += TAU;
    }
    a
}

/// Wraps an angle to (−π, π].
#[must_use]
pub fn wrap_angle(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Smooth 0→1 ramp with zero slope at both ends (3s² − 2s³).
#[must_use]
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Per-leg offsets of time phase ψ_i = −2π·lag_i: leg i must lag leg j by
/// (ψ_j − ψ_i)/2π of a cycle.
#[must_use]
pub fn phase_offsets(gait: Gait) -> [f64; LEG_COUNT] {
    gait.lags().map(|lag| -TAU * lag)
}

/// State of the oscillator network: the oscillators, plus the progress of a
/// gait transition (offsets blended from `offsets_from` to `offsets_to`).
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    pub q: [Vector2<f64>; LEG_COUNT],
    pub offsets_from: [f64; LEG_COUNT],
    pub offsets_to: [f64; LEG_COUNT],
    /// Progress of the gait blend, 0..=1 (1 = done).
    pub blend: f64,
}

/// The quantities held constant over one internal step.
#[derive(Clone, Copy, Debug)]
pub struct NetworkInputs {
    pub alpha: f64,
    pub b: f64,
    pub coupling_gain: f64,
    pub omega_swing: f64,
    pub omega_stance: f64,
    /// √μ_i in effect per leg (after eq. 8 and steering), rad.
    pub amplitude: [f64; LEG_COUNT],
}

impl Network {
    /// Oscillators at the gait's phases (LF at its hip maximum), on a radius of
    /// `start_share` of their amplitudes: from a small radius the Hopf
    /// dynamics grow the amplitude smoothly (radial rate αμ), so the robot
    /// starts walking without a jump in its commands.
    #[must_use]
    pub fn new(
        gait: Gait,
        amplitude: [f64; LEG_COUNT],
        omega_swing: f64,
        omega_stance: f64,
        start_share: f64,
    ) -> Self {
        let lags = gait.lags();
        let q = std::array::from_fn(|i| {
            let phi = lagging_phase(lags[i], omega_swing, omega_stance);
            Vector2::new(phi.cos(), phi.sin()) * (amplitude[i] * start_share)
        });
        let offsets = phase_offsets(gait);
        Self {
            q,
            offsets_from: offsets,
            offsets_to: offsets,
            blend: 1.0,
        }
    }

    /// Starts a smooth transition from the offsets in effect now to `gait`'s.
    pub fn change_gait(&mut self, gait: Gait) {
        let now = self.offsets();
        let to = phase_offsets(gait);
        // Each leg moves to its new offset by the shorter way round.
        self.offsets_from = now;
        self.offsets_to = std::array::from_fn(|i| now[i] + wrap_angle(to[i] - now[i]));
        self.blend = 0.0;
    }

    /// The phase offsets in effect (blended during a gait transition).
    #[must_use]
    pub fn offsets(&self) -> [f64; LEG_COUNT] {
        let s = smoothstep(self.blend);
        std::array::from_fn(|i| {
            self.offsets_from[i] + s * (self.offsets_to[i] - self.offsets_from[i])
        })
    }

    /// Coupling of eqs. (4)–(5) for the current state: the rotations R(θ_ij).
    ///
    /// The paper's θ_ij is a constant angle. With different stance and swing
    /// frequencies a constant angle cannot hold a constant lag in time: the
    /// angle between two legs that keep the lag changes along the cycle, and
    /// a constant θ_ij pulls the period, the duty factor and the amplitude off
    /// what was asked (by 3–12 % for K = 0.5–5 with the default walk). Here
    /// θ_ij is the angle that leg i must have *now*, given leg j's state, to
    /// lag it by lag_i − lag_j of a cycle in time: φ*_ij = Φ(Ψ(φ_j) + ψ_i − ψ_j)
    /// with Ψ the time phase of an angle (see [`time_phase`]) and θ_ij = φ*_ij − φ_j.
    /// At the phase-locked gait every coupling term then vanishes and each
    /// oscillator runs exactly as alone: period π/ω_swing + π/ω_stance, duty
    /// factor (π/ω_stance)/T and amplitude √μ_i (for large b).
    ///
    /// Returned premultiplied by s_ij = √μ_i/√μ_j (`amplitude` is √μ per leg),
    /// as the coupling matrices C_ij = s_ij·R(θ_ij) that [`Network::derivative`] uses.
    #[must_use]
    pub fn coupling_matrices(
        &self,
        amplitude: &[f64; LEG_COUNT],
        omega_swing: f64,
        omega_stance: f64,
    ) -> [[Matrix2<f64>; LEG_COUNT]; LEG_COUNT] {
        let offsets = self.offsets();
        let map = PhaseMap::new(omega_swing, omega_stance);
        let angle: [f64; LEG_COUNT] = std::array::from_fn(|j| self.q[j].y.atan2(self.q[j].x));
        let psi: [f64; LEG_COUNT] = std::array::from_fn(|j| map.time_phase(angle[j]));
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if i == j || amplitude[j] <= 0.0 {
                    Matrix2::zeros()
                } else {
                    let target = map.angle(psi[j] + offsets[i] - offsets[j]);
                    Rotation2::new(target - angle[j]).into_inner() * (amplitude[i] / amplitude[j])
                }
            })
        })
    }

    /// Time derivative of the network state, eqs. (1)–(5) with the amplitude
    /// compensation described in the module documentation.
    #[must_use]
    pub fn derivative(
        q: &[Vector2<f64>; LEG_COUNT],
        coupling: &[[Matrix2<f64>; LEG_COUNT]; LEG_COUNT],
        p: &NetworkInputs,
        gates: Option<&[Gate; LEG_COUNT]>,
    ) -> [Vector2<f64>; LEG_COUNT] {
        std::array::from_fn(|i| {
            let (x, z) = (q[i].x, q[i].y);
            let mu = p.amplitude[i] * p.amplitude[i];
            let radial = p.alpha * (mu - (x * x + z * z));
            // Contact feedback (super::feedback): a held oscillator keeps its
            // phase (radial term only); rule 3 pushes ż toward stance.
            let gate = gates.map_or(Gate::default(), |g| g[i]);
            if gate.hold {
                return Vector2::new(radial * x, radial * z);
            }
            let omega = frequency(z, p.b, p.omega_swing, p.omega_stance);
            let mut d = Vector2::new(radial * x - omega * z, radial * z + omega * x);
            if p.coupling_gain != 0.0 {
                // Σ_{j≠i} (s_ij R(θ_ij) q_j − q_i); C_ii = 0.
                let mut c = q[i] * -((LEG_COUNT - 1) as f64);
                for j in 0..LEG_COUNT {
                    c += coupling[i][j] * q[j];
                }
                d += c * p.coupling_gain;
            }
            if gate.push != 0.0 {
                d.y += gate.push;
            }
            d
        })
    }

    /// One classical Runge–Kutta step of length `h` (s), and the gait blend's progress.
    /// `coupling` is [`Network::coupling_matrices`] at the start of the step.
    pub fn step(
        &mut self,
        h: f64,
        p: &NetworkInputs,
        rot: &[[Matrix2<f64>; LEG_COUNT]; LEG_COUNT],
        gait_transition_time: f64,
        gates: Option<&[Gate; LEG_COUNT]>,
    ) {
        let q0 = self.q;
        let g = gates;
        let k1 = Self::derivative(&q0, rot, p, g);
        let k2 = Self::derivative(
            &std::array::from_fn(|i| q0[i] + k1[i] * (0.5 * h)),
            rot,
            p,
            g,
        );
        let k3 = Self::derivative(
            &std::array::from_fn(|i| q0[i] + k2[i] * (0.5 * h)),
            rot,
            p,
            g,
        );
        let k4 = Self::derivative(&std::array::from_fn(|i| q0[i] + k3[i] * h), rot, p, g);
        for i in 0..LEG_COUNT {
            self.q[i] = q0[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
        }
        if self.blend < 1.0 {
            self.blend = if gait_transition_time > 0.0 {
                (self.blend + h / gait_transition_time).min(1.0)
            } else {
                1.0
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logistic_is_finite_and_symmetric_for_huge_arguments() {
        for s in [-1e308, -800.0, -30.0, 0.0, 30.0, 800.0, 1e308] {
            let v = logistic(s);
            assert!(v.is_finite() && (0.0..=1.0).contains(&v), "σ({s}) = {v}");
            assert!((logistic(s) + logistic(-s) - 1.0).abs() < 1e-15);
        }
        assert_eq!(frequency(1e6, 1e3, 2.0, 5.0), 5.0);
        assert_eq!(frequency(-1e6, 1e3, 2.0, 5.0), 2.0);
    }

    #[test]
    fn lagging_phase_inverts_the_large_b_timing() {
        let (ws, wt) = (4.0 * PI, 4.0 * PI / 3.0);
        assert!((wrap_angle(lagging_phase(0.0, ws, wt))).abs() < 1e-12);
        // A quarter period behind: the whole 0.25 s swing remains, φ = π.
        assert!((lagging_phase(0.25, ws, wt) - PI).abs() < 1e-12);
        assert!((lagging_phase(0.5, ws, wt) - (PI - wt * 0.25)).abs() < 1e-12);
    }
}
