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

use nalgebra::Vector2;
use std::f64::consts::{LN_2, PI, TAU};

use super::atan;
use super::feedback::Gate;
use super::{Gait, LEG_COUNT};

/// Above this argument 1/(1 + e^{−s}) is 1.0 exactly in f64: e^{−37} < 2^{−53},
/// half an ulp of 1, so 1 + e^{−s} rounds to 1. Skipping the exp there is exact.
const LOGISTIC_ONE_ABOVE: f64 = 37.0;

/// Logistic function 1/(1 + e^{−s}) in a form that never overflows.
#[must_use]
#[inline]
pub fn logistic(s: f64) -> f64 {
    if s > LOGISTIC_ONE_ABOVE {
        1.0
    } else if s >= 0.0 {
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

/// Eq. (3) as [`frequency`], bit for bit, with the sigmoid's exp skipped
/// where it cannot change the result (deep in swing, see [`swing_floor`]; deep
/// in stance, see [`logistic`]): with b = 500 most of a cycle.
#[must_use]
#[inline]
pub fn frequency_saturated(z: f64, p: &NetworkInputs) -> f64 {
    let s = p.b * z;
    if s < p.swing_floor {
        p.omega_swing
    } else {
        frequency(z, p.b, p.omega_swing, p.omega_stance)
    }
}

/// The argument of eq. (3)'s sigmoid below which ω is ω_swing exactly in f64.
///
/// There σ(s) = e^s (1 + e^s rounds to 1 below −37), and the term
/// (ω_stance − ω_swing)·e^s is below a quarter ulp of ω_swing (ulp(ω) >
/// ω·2^{−53}; the quarter covers the ulp below a power of two and the
/// product's own rounding, with a margin of 2^{−1}), so ω_swing + that term
/// rounds to ω_swing.
#[must_use]
pub fn swing_floor(omega_swing: f64, omega_stance: f64) -> f64 {
    let ratio = omega_swing / (omega_stance - omega_swing).abs();
    // ratio = inf (equal frequencies) gives −37: every σ there adds exactly 0.
    (ratio.ln() - 56.0 * LN_2).min(-LOGISTIC_ONE_ABOVE)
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

/// A rotation scaled by a gain, s·R(θ), as the complex number s·e^{iθ}:
/// applying it to q = (x, z) is one complex multiplication, and composing two
/// is another, with no sin or cos.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Turn {
    /// s·cos θ.
    pub re: f64,
    /// s·sin θ.
    pub im: f64,
}

impl Turn {
    /// No coupling (s = 0).
    pub const ZERO: Turn = Turn { re: 0.0, im: 0.0 };
    /// R(0).
    pub const IDENTITY: Turn = Turn { re: 1.0, im: 0.0 };
    /// A table slot not yet computed.
    const UNSET: Turn = Turn {
        re: f64::NAN,
        im: f64::NAN,
    };

    /// R(θ), one sin/cos.
    #[must_use]
    #[inline]
    pub fn of_angle(theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self { re: c, im: s }
    }

    /// R(φ) from a point at angle φ, by normalising it (no sin or cos).
    /// The origin, which has no angle, gives R(0).
    #[must_use]
    #[inline]
    pub fn of_point(q: &Vector2<f64>) -> Self {
        let r = (q.x * q.x + q.y * q.y).sqrt();
        if r > 0.0 && r.is_finite() {
            Self {
                re: q.x / r,
                im: q.y / r,
            }
        } else {
            Self::IDENTITY
        }
    }

    /// s·R(θ) from R(θ).
    #[must_use]
    #[inline]
    pub fn scaled(self, s: f64) -> Self {
        Self {
            re: self.re * s,
            im: self.im * s,
        }
    }

    /// R(θ₁ + θ₂) = R(θ₁)·R(θ₂): the complex product.
    #[must_use]
    #[inline]
    pub fn then(self, other: Self) -> Self {
        Self {
            re: self.re * other.re - self.im * other.im,
            im: self.re * other.im + self.im * other.re,
        }
    }

    /// R(nθ) from R(θ) by repeated multiplication (|n| small).
    #[must_use]
    pub fn power(self, n: i32) -> Self {
        let base = if n < 0 {
            Self {
                re: self.re,
                im: -self.im,
            }
        } else {
            self
        };
        (0..n.unsigned_abs()).fold(Self::IDENTITY, |acc, _| acc.then(base))
    }

    /// s·R(θ)·q. The same operations, in the same order, as the matrix
    /// product [[s cos θ, −s sin θ], [s sin θ, s cos θ]]·q.
    #[must_use]
    #[inline]
    pub fn apply(self, q: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.re * q.x - self.im * q.y, self.im * q.x + self.re * q.y)
    }
}

/// The coupling terms s_ij·R(θ_ij) of all pairs (zero on the diagonal).
pub type Coupling = [[Turn; LEG_COUNT]; LEG_COUNT];

/// Largest |n| for which R(κφ) with an integer κ = n is taken as a power of
/// R(φ) rather than with a sin/cos.
const MAX_POWER: i32 = 8;

/// Half of a cycle of a leg or of a target: stance (0 ≤ φ ≤ π) or swing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Half {
    Stance = 0,
    Swing = 1,
}

/// Wraps by −2πm, m in −M_RANGE..=M_RANGE, that the table holds; others are
/// computed directly (offsets far outside one turn, after many transitions).
const M_RANGE: i32 = 2;
const M_COUNT: usize = (2 * M_RANGE + 1) as usize;

/// The parts of the coupling angles θ_ij of [`Network::coupling`] that are
/// constant while the phase offsets and the frequencies are, so that a
/// substep needs no sin/cos per pair.
///
/// With φ̂_j ∈ [0, 2π) the angle of leg j, ψ_j = Ψ(φ̂_j) its time phase and
/// ψ* = ψ_j + Δ − 2πm the wrapped target phase (Δ below), the two maps Ψ
/// and Φ are linear on each half cycle, so θ_ij = Φ(ψ*) − φ̂_j is, for the
/// halves of leg j and of the target and for the wrap m,
///
/// ```text
/// stance → stance: θ = (Δ − 2πm)/s_st               (constant)
/// swing  → swing:  θ = (Δ − 2πm)/s_sw               (constant)
/// stance → swing:  θ = π + (Δ − 2πm − ψ_π)/s_sw + (s_st/s_sw − 1)·φ̂_j
/// swing  → stance: θ = (ψ_π − π·s_sw + Δ − 2πm)/s_st + (s_sw/s_st − 1)·φ̂_j
/// ```
///
/// with Δ = offset_i − offset_j, s_st, s_sw the slopes of Ψ ([`PhaseMap`]) and
/// ψ_π = Ψ(π). R(θ) is then R(constant), from this table, times R(κφ̂_j), one
/// per leg and substep (a power of R(φ̂_j) when κ is an integer: κ = 2 in
/// stance with the default duty factor 0.75). The table is filled lazily and
/// is a pure function of its key, so a decoded controller (which starts with
/// an empty table) goes on bit for bit.
#[derive(Clone, Debug)]
pub struct CouplingTable {
    offsets: [f64; LEG_COUNT],
    omega_swing: f64,
    omega_stance: f64,
    map: PhaseMap,
    /// offset_i − offset_j per [i·4 + j].
    shift: [f64; LEG_COUNT * LEG_COUNT],
    /// κ for leg j in stance (target in swing) and in swing (target in stance).
    kappa: [f64; 2],
    /// κ when it is an integer of at most [`MAX_POWER`].
    kappa_power: [Option<i32>; 2],
    /// R(constant) per [i][j][2·half_j + half_target][m + M_RANGE]; NaN: not yet computed.
    turns: [[[Turn; M_COUNT]; 4]; LEG_COUNT * LEG_COUNT],
}

impl CouplingTable {
    /// An empty table for these offsets and frequencies.
    #[must_use]
    pub fn new(offsets: [f64; LEG_COUNT], omega_swing: f64, omega_stance: f64) -> Self {
        let map = PhaseMap::new(omega_swing, omega_stance);
        let kappa = [
            map.stance_scale / map.swing_scale - 1.0,
            map.swing_scale / map.stance_scale - 1.0,
        ];
        let kappa_power = kappa.map(|k| {
            let n = k.round();
            ((k - n).abs() <= 1e-12 * k.abs().max(1.0) && n.abs() <= f64::from(MAX_POWER))
                .then_some(n as i32)
        });
        Self {
            offsets,
            omega_swing,
            omega_stance,
            map,
            shift: std::array::from_fn(|k| offsets[k / LEG_COUNT] - offsets[k % LEG_COUNT]),
            kappa,
            kappa_power,
            turns: [[[Turn::UNSET; M_COUNT]; 4]; LEG_COUNT * LEG_COUNT],
        }
    }

    /// Whether the table is the one of these offsets and frequencies.
    #[must_use]
    pub fn is_for(&self, offsets: &[f64; LEG_COUNT], omega_swing: f64, omega_stance: f64) -> bool {
        self.offsets == *offsets
            && self.omega_swing == omega_swing
            && self.omega_stance == omega_stance
    }

    /// The constant angle of θ_ij for these halves and wrap (see the type's documentation).
    #[must_use]
    fn constant_angle(&self, i: usize, j: usize, leg: Half, target: Half, m: i32) -> f64 {
        let map = &self.map;
        let shift = self.offsets[i] - self.offsets[j] - TAU * f64::from(m);
        match (leg, target) {
            (Half::Stance, Half::Stance) => shift / map.stance_scale,
            (Half::Swing, Half::Swing) => shift / map.swing_scale,
            (Half::Stance, Half::Swing) => PI + (shift - map.psi_at_pi) / map.swing_scale,
            (Half::Swing, Half::Stance) => {
                (map.psi_at_pi - PI * map.swing_scale + shift) / map.stance_scale
            }
        }
    }

    /// R(constant) of pair (i, j), from the table or computed into it; None
    /// for a wrap outside the table's range.
    fn constant_turn(
        &mut self,
        i: usize,
        j: usize,
        leg: Half,
        target: Half,
        m: i32,
    ) -> Option<Turn> {
        if !(-M_RANGE..=M_RANGE).contains(&m) {
            return None;
        }
        let k = (m + M_RANGE) as usize;
        let case = 2 * leg as usize + target as usize;
        let slot = self.turns[i * LEG_COUNT + j][case][k];
        if !slot.re.is_nan() {
            return Some(slot);
        }
        let t = Turn::of_angle(self.constant_angle(i, j, leg, target, m));
        self.turns[i * LEG_COUNT + j][case][k] = t;
        Some(t)
    }

    /// R(κφ̂) for a leg at `q` (angle φ̂ = `phi_hat`) in half `leg`.
    #[must_use]
    fn varying_turn(&self, leg: Half, q: &Vector2<f64>, phi_hat: f64) -> Turn {
        match self.kappa_power[leg as usize] {
            Some(n) => Turn::of_point(q).power(n),
            None => Turn::of_angle(self.kappa[leg as usize] * phi_hat),
        }
    }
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
    /// [`swing_floor`] of the two frequencies.
    pub swing_floor: f64,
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
    /// with Ψ the time phase of an angle (see [`PhaseMap`]) and θ_ij = φ*_ij − φ_j.
    /// At the phase-locked gait every coupling term then vanishes and each
    /// oscillator runs exactly as alone: period π/ω_swing + π/ω_stance, duty
    /// factor (π/ω_stance)/T and amplitude √μ_i (for large b).
    ///
    /// Returned premultiplied by s_ij = √μ_i/√μ_j (`amplitude` is √μ per leg),
    /// as the coupling terms C_ij = s_ij·R(θ_ij) that [`Network::derivative`] uses.
    ///
    /// With a `table` for the offsets in effect (outside gait transitions) the
    /// rotations come from its constant parts ([`CouplingTable`]): the same
    /// angles to rounding, without a sin/cos per pair. Without one (during a
    /// transition, when the offsets change every substep) each θ_ij is
    /// computed and turned into a rotation directly.
    #[must_use]
    pub fn coupling(
        &self,
        amplitude: &[f64; LEG_COUNT],
        omega_swing: f64,
        omega_stance: f64,
        table: Option<&mut CouplingTable>,
    ) -> Coupling {
        let angle: [f64; LEG_COUNT] =
            std::array::from_fn(|j| atan::atan2(self.q[j].y, self.q[j].x));
        let mut out = [[Turn::ZERO; LEG_COUNT]; LEG_COUNT];
        let Some(table) = table else {
            let offsets = self.offsets();
            let map = PhaseMap::new(omega_swing, omega_stance);
            let psi: [f64; LEG_COUNT] = std::array::from_fn(|j| map.time_phase(angle[j]));
            for (i, row) in out.iter_mut().enumerate() {
                for (j, c) in row.iter_mut().enumerate() {
                    if i != j && amplitude[j] > 0.0 {
                        let target = map.angle(psi[j] + offsets[i] - offsets[j]);
                        *c = Turn::of_angle(target - angle[j]).scaled(amplitude[i] / amplitude[j]);
                    }
                }
            }
            return out;
        };
        let map = table.map;
        for j in 0..LEG_COUNT {
            if amplitude[j] <= 0.0 {
                continue;
            }
            let phi_hat = wrap_positive(angle[j]);
            let (leg, psi) = if phi_hat <= PI {
                (Half::Stance, phi_hat * map.stance_scale)
            } else {
                (
                    Half::Swing,
                    map.psi_at_pi + (phi_hat - PI) * map.swing_scale,
                )
            };
            let inverse_amplitude = 1.0 / amplitude[j];
            // R(κφ̂_j), computed once for all i that need it.
            let mut varying = None;
            for (i, row) in out.iter_mut().enumerate() {
                if i == j {
                    continue;
                }
                let s = amplitude[i] * inverse_amplitude;
                let raw = psi + table.shift[i * LEG_COUNT + j];
                // ψ* = raw − 2πm in [0, 2π) (to rounding: either end of the
                // interval gives the same rotation); the truncating cast is a
                // floor for the small positive argument.
                let m = ((raw * (1.0 / TAU) + f64::from(M_RANGE + 1)) as i32) - (M_RANGE + 1);
                let wrapped = raw - TAU * f64::from(m);
                let target = if wrapped <= map.psi_at_pi {
                    Half::Stance
                } else {
                    Half::Swing
                };
                row[j] = match table.constant_turn(i, j, leg, target, m) {
                    Some(t) if leg == target => t.scaled(s),
                    Some(t) => {
                        let v = *varying
                            .get_or_insert_with(|| table.varying_turn(leg, &self.q[j], phi_hat));
                        t.then(v).scaled(s)
                    }
                    None => {
                        let offsets = self.offsets();
                        let wrapped = wrap_positive(psi + offsets[i] - offsets[j]);
                        Turn::of_angle(map.angle(wrapped) - angle[j]).scaled(s)
                    }
                };
            }
        }
        out
    }

    /// Time derivative of the network state, eqs. (1)–(5) with the amplitude
    /// compensation described in the module documentation.
    #[must_use]
    pub fn derivative(
        q: &[Vector2<f64>; LEG_COUNT],
        coupling: &Coupling,
        p: &NetworkInputs,
        gates: Option<&[Gate; LEG_COUNT]>,
    ) -> [Vector2<f64>; LEG_COUNT] {
        // Two copies of the same code: without feedback the gates' tests fold away.
        match gates {
            None => Self::derivative_gated(q, coupling, p, |_| Gate::default()),
            Some(g) => Self::derivative_gated(q, coupling, p, |i| g[i]),
        }
    }

    /// [`Network::derivative`] with the gate of leg i from `gate(i)`.
    #[must_use]
    #[inline(always)]
    fn derivative_gated(
        q: &[Vector2<f64>; LEG_COUNT],
        coupling: &Coupling,
        p: &NetworkInputs,
        gate: impl Fn(usize) -> Gate,
    ) -> [Vector2<f64>; LEG_COUNT] {
        // Eq. (3) for every leg first, so that its exp calls (which clobber
        // every floating-point register) do not interrupt the rest.
        let omega: [f64; LEG_COUNT] = std::array::from_fn(|i| frequency_saturated(q[i].y, p));
        let mut out = [Vector2::zeros(); LEG_COUNT];
        for (i, d_out) in out.iter_mut().enumerate() {
            let (x, z) = (q[i].x, q[i].y);
            let mu = p.amplitude[i] * p.amplitude[i];
            let radial = p.alpha * (mu - (x * x + z * z));
            // Contact feedback (super::feedback): a held oscillator keeps its
            // phase (radial term only); rule 3 pushes ż toward stance.
            let gate = gate(i);
            if gate.hold {
                *d_out = Vector2::new(radial * x, radial * z);
                continue;
            }
            let mut d = Vector2::new(radial * x - omega[i] * z, radial * z + omega[i] * x);
            if p.coupling_gain != 0.0 {
                // Σ_{j≠i} (s_ij R(θ_ij) q_j − q_i), in the order of j.
                let mut c = q[i] * -((LEG_COUNT - 1) as f64);
                for (j, (t, qj)) in coupling[i].iter().zip(q).enumerate() {
                    if j != i {
                        c += t.apply(qj);
                    }
                }
                d += c * p.coupling_gain;
            }
            if gate.push != 0.0 {
                d.y += gate.push;
            }
            *d_out = d;
        }
        out
    }

    /// One classical Runge–Kutta step of length `h` (s), and the gait blend's progress.
    /// `coupling` is [`Network::coupling`] at the start of the step, `k1` the
    /// derivative there when the caller has it already (the same value, computed once).
    pub fn step(
        &mut self,
        h: f64,
        p: &NetworkInputs,
        rot: &Coupling,
        gait_transition_time: f64,
        gates: Option<&[Gate; LEG_COUNT]>,
        k1: Option<&[Vector2<f64>; LEG_COUNT]>,
    ) {
        let q0 = self.q;
        let g = gates;
        let k1 = match k1 {
            Some(k) => *k,
            None => Self::derivative(&q0, rot, p, g),
        };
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

    /// The table's rotations are the direct ones to rounding, for integer and
    /// non-integer frequency ratios, every gait and offsets a few turns out.
    #[test]
    fn coupling_from_the_table_equals_the_direct_rotations() {
        let amplitude = [0.15, 0.12, 0.15, 0.18];
        for (ws, wt) in [
            (4.0 * PI, 4.0 * PI / 3.0),
            (3.0, 2.2),
            (5.0, 5.0),
            (2.0, 7.0),
        ] {
            for gait in Gait::ALL {
                for shift in [0.0, -TAU, 2.0 * TAU, 0.3] {
                    let mut net = Network::new(gait, amplitude, ws, wt, 1.0);
                    net.offsets_from = net.offsets_from.map(|o| o + shift);
                    net.offsets_to = net.offsets_from;
                    let mut table = CouplingTable::new(net.offsets(), ws, wt);
                    for k in 0..200 {
                        // Legs spread round their cycles, off the gait's phases.
                        net.q = std::array::from_fn(|i| {
                            let a = 0.0377 * k as f64 + 1.3 * i as f64;
                            Vector2::new(a.cos(), a.sin()) * amplitude[i]
                        });
                        let direct = net.coupling(&amplitude, ws, wt, None);
                        let cached = net.coupling(&amplitude, ws, wt, Some(&mut table));
                        for (a, b) in direct.iter().flatten().zip(cached.iter().flatten()) {
                            assert!(
                                (a.re - b.re).abs() < 1e-12 && (a.im - b.im).abs() < 1e-12,
                                "{ws} {wt} {gait:?} {shift} {k}: {a:?} against {b:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn saturated_frequency_is_the_frequency_bit_for_bit() {
        for (ws, wt) in [
            (4.0 * PI, 4.0 * PI / 3.0),
            (1.0, 1000.0),
            (1000.0, 1.0),
            (2.0, 2.0),
        ] {
            let p = NetworkInputs {
                alpha: 100.0,
                b: 500.0,
                coupling_gain: 2.0,
                omega_swing: ws,
                omega_stance: wt,
                amplitude: [0.15; LEG_COUNT],
                swing_floor: swing_floor(ws, wt),
            };
            for k in -4000..=4000 {
                let z = f64::from(k) * 1e-4;
                assert_eq!(
                    frequency_saturated(z, &p).to_bits(),
                    frequency(z, p.b, ws, wt).to_bits(),
                    "z = {z}, ω = {ws}, {wt}"
                );
            }
        }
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
