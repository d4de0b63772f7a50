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
        // R(θ)·R(θ)… from R(θ) itself, not from R(0)·R(θ): the same bits (up
        // to the sign of a zero), one multiplication fewer; n = 2 (κ in
        // stance with the default duty factor) without a loop.
        match n.unsigned_abs() {
            0 => Self::IDENTITY,
            1 => base,
            2 => base.then(base),
            k => (1..k).fold(base, |acc, _| acc.then(base)),
        }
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

/// The four oscillators' states (or their rates) as lanes, x and z apart, so
/// that eqs. (1)–(5) are evaluated for several legs per vector instruction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lanes {
    pub x: [f64; LEG_COUNT],
    pub z: [f64; LEG_COUNT],
}

impl Lanes {
    #[must_use]
    #[inline]
    pub fn of(q: &[Vector2<f64>; LEG_COUNT]) -> Self {
        Self {
            x: q.map(|q| q.x),
            z: q.map(|q| q.y),
        }
    }

    /// The same states as points (x, z).
    #[must_use]
    #[inline]
    pub fn points(&self) -> [Vector2<f64>; LEG_COUNT] {
        std::array::from_fn(|i| Vector2::new(self.x[i], self.z[i]))
    }

    /// self + k·s, per component (an RK4 stage's state).
    #[must_use]
    #[inline]
    fn plus_scaled(&self, k: &Self, s: f64) -> Self {
        Self {
            x: std::array::from_fn(|i| self.x[i] + k.x[i] * s),
            z: std::array::from_fn(|i| self.z[i] + k.z[i] * s),
        }
    }
}

/// A [`Coupling`] by columns, as lanes: `re[j][i]`, `im[j][i]` are C_ij's, so
/// that leg j's contribution to every leg is one vector operation. The
/// diagonal is zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CouplingLanes {
    pub re: [[f64; LEG_COUNT]; LEG_COUNT],
    pub im: [[f64; LEG_COUNT]; LEG_COUNT],
}

impl CouplingLanes {
    #[must_use]
    #[inline]
    pub fn of(c: &Coupling) -> Self {
        let column = |j: usize, part: fn(&Turn) -> f64| {
            std::array::from_fn(|i| if i == j { 0.0 } else { part(&c[i][j]) })
        };
        Self {
            re: std::array::from_fn(|j| column(j, |t| t.re)),
            im: std::array::from_fn(|j| column(j, |t| t.im)),
        }
    }

    /// The same coupling by pairs.
    #[must_use]
    pub fn turns(&self) -> Coupling {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| Turn {
                re: self.re[j][i],
                im: self.im[j][i],
            })
        })
    }
}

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
/// stance with the default duty factor 0.75).
///
/// Which constant applies (the halves and m) changes only where ψ_j + Δ
/// crosses 2πk or 2πk + ψ_π: at most two angles φ̂_j in each half of leg j's
/// cycle (`Segments`). The table keeps them as unit vectors, with the
/// rotations of every pair (·, j) on each interval between them (`Column`),
/// so that a substep finds leg j's three rotations by the signs of cross
/// products with q_j, with no angle and no decision per pair: the atan2 of φ̂_j
/// is left to the cases that need φ̂_j itself (a non-integer κ, a wrap outside
/// the table). The table is filled lazily, a column (j, half) at a time, up
/// to 15 sin/cos each: up to 60 in the substep after the frequencies or the
/// offsets change, cheap for occasional changes but not for frequencies
/// changed at every step. It is a pure function of its key, so a decoded
/// controller (which starts with an empty table) goes on bit for bit.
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
    /// The segments of every pair (·, j) per [j][half of leg j].
    columns: [[Column; 2]; LEG_COUNT],
}

/// Most boundaries of one half of leg j's cycle: two per pair (see [`Segments`]).
const COLUMN_BOUNDS: usize = 2 * (LEG_COUNT - 1);

/// The [`Segments`] of the pairs (i, j) of every i at once, per half of leg
/// j: the boundaries of all three pairs, sorted, cut the half into intervals
/// on each of which every pair's rotation is one part, found in advance. A
/// substep then finds leg j's interval (the number of boundaries it is past)
/// and has the three rotations with no decision per pair.
#[derive(Clone, Copy, Debug)]
struct Column {
    /// Whether the column was computed.
    set: bool,
    /// The boundaries' R(φ̂), ascending, as [`Segments::bounds`]; the slots
    /// beyond the last are zero, which no point is past.
    bound_re: [f64; COLUMN_BOUNDS],
    bound_im: [f64; COLUMN_BOUNDS],
    /// R(constant) per [interval][i], as lanes (zero for i = j and for the
    /// parts computed from the angles).
    turn_re: [[f64; LEG_COUNT]; COLUMN_BOUNDS + 1],
    turn_im: [[f64; LEG_COUNT]; COLUMN_BOUNDS + 1],
    /// 1 where the part is [`Part::Varying`], else 0, per [interval][i]: a
    /// number, so that every lane's rotation is one formula (see
    /// [`Network::coupling_into`]).
    varying_lanes: [[f64; LEG_COUNT]; COLUMN_BOUNDS + 1],
    /// Where the part is [`Part::Direct`], per [interval][i].
    direct_lanes: [[bool; LEG_COUNT]; COLUMN_BOUNDS + 1],
    /// Whether any part of an interval is [`Part::Varying`] or [`Part::Direct`].
    varying: [bool; COLUMN_BOUNDS + 1],
    direct: [bool; COLUMN_BOUNDS + 1],
}

impl Column {
    /// A table slot not yet computed.
    const UNSET: Self = Self {
        set: false,
        bound_re: [0.0; COLUMN_BOUNDS],
        bound_im: [0.0; COLUMN_BOUNDS],
        turn_re: [[0.0; LEG_COUNT]; COLUMN_BOUNDS + 1],
        turn_im: [[0.0; LEG_COUNT]; COLUMN_BOUNDS + 1],
        varying_lanes: [[0.0; LEG_COUNT]; COLUMN_BOUNDS + 1],
        direct_lanes: [[false; LEG_COUNT]; COLUMN_BOUNDS + 1],
        varying: [false; COLUMN_BOUNDS + 1],
        direct: [false; COLUMN_BOUNDS + 1],
    };

    /// The interval leg j's point `q` (of this half) is in: how many
    /// boundaries it is past.
    #[must_use]
    #[inline]
    fn interval(&self, q: &Vector2<f64>) -> usize {
        (0..COLUMN_BOUNDS)
            .map(|b| usize::from(self.bound_re[b] * q.y - self.bound_im[b] * q.x > 0.0))
            .sum()
    }
}

/// The pieces of one half of leg j's cycle (φ̂_j in [0, π] or (π, 2π)) on which
/// pair (i, j) has one constant of [`CouplingTable`].
#[derive(Clone, Copy, Debug)]
struct Segments {
    /// How many boundaries there are (at most 2).
    count: usize,
    /// R(φ̂) at each boundary, ascending: φ̂_j is past boundary b when
    /// b.re·z_j − b.im·x_j = r·sin(φ̂_j − φ̂_b) > 0 (both in the same half).
    /// The slots beyond `count` are zero, which no point is past.
    bounds: [Turn; 2],
    /// The time phase ψ_j of each boundary (to sort them).
    bound_psi: [f64; 2],
    /// The rotation on each segment, from the first.
    parts: [Part; 3],
}

/// The rotation R(θ_ij) on one segment.
#[derive(Clone, Copy, Debug)]
enum Part {
    /// Leg j and its target in the same half: R(constant).
    Constant(Turn),
    /// In different halves: R(constant)·R(κφ̂_j).
    Varying(Turn),
    /// A wrap outside the table's range: computed from the angles.
    Direct,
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
            columns: [[Column::UNSET; 2]; LEG_COUNT],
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

    /// The wrap m and the target's half for ψ* = ψ_j + Δ_ij = `raw` − 2πm
    /// (ψ* in [0, 2π) to rounding: either end of the interval gives the same
    /// rotation); the truncating cast is a floor for the small positive
    /// argument, and any m it gets wrong is outside the table's range.
    #[must_use]
    fn wrap(&self, raw: f64) -> (i32, Half) {
        let m = ((raw * (1.0 / TAU) + f64::from(M_RANGE + 1)) as i32) - (M_RANGE + 1);
        let wrapped = raw - TAU * f64::from(m);
        let target = if wrapped <= self.map.psi_at_pi {
            Half::Stance
        } else {
            Half::Swing
        };
        (m, target)
    }

    /// The segments of pairs (·, j) in half `leg` of leg j, from the table or
    /// computed into it (by reference: they are some 800 bytes).
    #[inline]
    fn column(&mut self, j: usize, leg: Half) -> &Column {
        if !self.columns[j][leg as usize].set {
            self.columns[j][leg as usize] = self.new_column(j, leg);
        }
        &self.columns[j][leg as usize]
    }

    /// [`CouplingTable::column`] computed.
    #[must_use]
    fn new_column(&self, j: usize, leg: Half) -> Column {
        let pairs: [Option<Segments>; LEG_COUNT] =
            std::array::from_fn(|i| (i != j).then(|| self.new_segments(i, j, leg)));
        // Every boundary as (ψ, R(φ̂), pair), sorted by ψ (φ̂ grows with ψ).
        let mut bounds = [(f64::INFINITY, Turn::ZERO, 0); COLUMN_BOUNDS];
        let mut n = 0;
        for (i, s) in pairs.iter().enumerate() {
            if let Some(s) = s {
                for b in 0..s.count {
                    bounds[n] = (s.bound_psi[b], s.bounds[b], i);
                    n += 1;
                }
            }
        }
        bounds[..n].sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut c = Column::UNSET;
        c.set = true;
        for (b, &(_, t, _)) in bounds[..n].iter().enumerate() {
            c.bound_re[b] = t.re;
            c.bound_im[b] = t.im;
        }
        // Interval k is past the first k boundaries: each pair is past those of them that are its own.
        let mut past = [0; LEG_COUNT];
        for k in 0..=n {
            if k > 0 {
                past[bounds[k - 1].2] += 1;
            }
            for (i, s) in pairs.iter().enumerate() {
                if let Some(s) = s {
                    let (t, varying, direct) = match s.parts[past[i]] {
                        Part::Constant(t) => (t, false, false),
                        Part::Varying(t) => (t, true, false),
                        Part::Direct => (Turn::ZERO, false, true),
                    };
                    c.turn_re[k][i] = t.re;
                    c.turn_im[k][i] = t.im;
                    c.varying_lanes[k][i] = f64::from(u8::from(varying));
                    c.direct_lanes[k][i] = direct;
                    c.varying[k] |= varying;
                    c.direct[k] |= direct;
                }
            }
        }
        c
    }

    /// The segments of pair (i, j) in half `leg`: the time phases ψ in the
    /// half at which ψ + Δ_ij is 2πk or 2πk + ψ_π (an open interval shorter
    /// than 2π holds at most one of each), and on each segment the constant
    /// of its halves and wrap, found at its middle.
    #[must_use]
    fn new_segments(&self, i: usize, j: usize, leg: Half) -> Segments {
        let map = self.map;
        let shift = self.shift[i * LEG_COUNT + j];
        let (lo, hi) = match leg {
            Half::Stance => (0.0, map.psi_at_pi),
            Half::Swing => (map.psi_at_pi, TAU),
        };
        let mut edges = [lo, hi, hi, hi];
        let mut count = 0;
        let k0 = ((lo + shift) * (1.0 / TAU)).floor() - 1.0;
        for k in 0..4_u8 {
            let turn = TAU * (k0 + f64::from(k));
            for raw in [turn, turn + map.psi_at_pi] {
                let psi = raw - shift;
                if psi > lo && psi < hi && count < 2 {
                    count += 1;
                    edges[count] = psi;
                }
            }
        }
        edges[count + 1] = hi;
        let mut bounds = [Turn::ZERO; 2];
        for (b, &psi) in bounds.iter_mut().zip(&edges[1..=count]) {
            *b = Turn::of_angle(map.angle(psi));
        }
        let mut parts = [Part::Direct; 3];
        for (k, part) in parts.iter_mut().enumerate().take(count + 1) {
            let (m, target) = self.wrap(0.5 * (edges[k] + edges[k + 1]) + shift);
            if (-M_RANGE..=M_RANGE).contains(&m) {
                let t = Turn::of_angle(self.constant_angle(i, j, leg, target, m));
                *part = if leg == target {
                    Part::Constant(t)
                } else {
                    Part::Varying(t)
                };
            }
        }
        Segments {
            count,
            bounds,
            bound_psi: [edges[1], edges[2]],
            parts,
        }
    }

    /// R(κφ̂) for a leg at `q` in half `leg`.
    #[must_use]
    fn varying_turn(&self, leg: Half, q: &Vector2<f64>) -> Turn {
        match self.kappa_power[leg as usize] {
            Some(n) => Turn::of_point(q).power(n),
            None => Turn::of_angle(self.kappa[leg as usize] * wrap_positive(atan::atan2(q.y, q.x))),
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
        self.coupling_lanes(amplitude, omega_swing, omega_stance, table)
            .turns()
    }

    /// [`Network::coupling`] as lanes, for [`Network::derivative_lanes`].
    #[must_use]
    pub fn coupling_lanes(
        &self,
        amplitude: &[f64; LEG_COUNT],
        omega_swing: f64,
        omega_stance: f64,
        table: Option<&mut CouplingTable>,
    ) -> CouplingLanes {
        let mut out = CouplingLanes::default();
        self.coupling_into(amplitude, omega_swing, omega_stance, table, &mut out);
        out
    }

    /// [`Network::coupling_lanes`] written into `out` (every entry), for a
    /// caller that keeps it: no copy of its 256 bytes per substep.
    #[inline(always)]
    pub fn coupling_into(
        &self,
        amplitude: &[f64; LEG_COUNT],
        omega_swing: f64,
        omega_stance: f64,
        table: Option<&mut CouplingTable>,
        out: &mut CouplingLanes,
    ) {
        let Some(table) = table else {
            let mut out_pairs = [[Turn::ZERO; LEG_COUNT]; LEG_COUNT];
            let angle: [f64; LEG_COUNT] =
                std::array::from_fn(|j| atan::atan2(self.q[j].y, self.q[j].x));
            let offsets = self.offsets();
            let map = PhaseMap::new(omega_swing, omega_stance);
            let psi: [f64; LEG_COUNT] = std::array::from_fn(|j| map.time_phase(angle[j]));
            for (i, row) in out_pairs.iter_mut().enumerate() {
                for (j, c) in row.iter_mut().enumerate() {
                    if i != j && amplitude[j] > 0.0 {
                        let target = map.angle(psi[j] + offsets[i] - offsets[j]);
                        *c = Turn::of_angle(target - angle[j]).scaled(amplitude[i] / amplitude[j]);
                    }
                }
            }
            *out = CouplingLanes::of(&out_pairs);
            return;
        };
        for (j, q) in self.q.iter().enumerate() {
            if amplitude[j] <= 0.0 {
                out.re[j] = [0.0; LEG_COUNT];
                out.im[j] = [0.0; LEG_COUNT];
                continue;
            }
            // φ̂_j ≤ π (stance) exactly when z_j ≥ 0, to rounding.
            let leg = if q.y < 0.0 { Half::Swing } else { Half::Stance };
            let inverse_amplitude = 1.0 / amplitude[j];
            let column = table.column(j, leg);
            let k = column.interval(q);
            let (mut re, mut im) = (column.turn_re[k], column.turn_im[k]);
            if column.varying[k] {
                // R(constant)·w with w = R(κφ̂_j) where the halves differ (b = 1)
                // and w = R(0) where they do not (b = 0): 1 − b + b·v and b·v
                // are v or (1, 0) exactly, and R·R(0) is R (to the sign of a zero).
                let b = column.varying_lanes[k];
                let v = table.varying_turn(leg, q);
                for i in 0..LEG_COUNT {
                    let w = Turn {
                        re: (1.0 - b[i]) + b[i] * v.re,
                        im: b[i] * v.im,
                    };
                    let t = Turn {
                        re: re[i],
                        im: im[i],
                    }
                    .then(w);
                    (re[i], im[i]) = (t.re, t.im);
                }
            }
            let column = &table.columns[j][leg as usize];
            for i in 0..LEG_COUNT {
                let s = amplitude[i] * inverse_amplitude;
                out.re[j][i] = re[i] * s;
                out.im[j][i] = im[i] * s;
            }
            if column.direct[k] {
                let direct = column.direct_lanes[k];
                for i in (0..LEG_COUNT).filter(|&i| direct[i]) {
                    let map = table.map;
                    let angle = atan::atan2(q.y, q.x);
                    let offsets = self.offsets();
                    let wrapped = wrap_positive(map.time_phase(angle) + offsets[i] - offsets[j]);
                    let t = Turn::of_angle(map.angle(wrapped) - angle)
                        .scaled(amplitude[i] * inverse_amplitude);
                    out.re[j][i] = t.re;
                    out.im[j][i] = t.im;
                }
            }
        }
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
        Self::derivative_lanes(&Lanes::of(q), &CouplingLanes::of(coupling), p, gates).points()
    }

    /// [`Network::derivative`] on lanes: the same operations in the same
    /// order per leg, so the same bits, with the legs side by side.
    #[must_use]
    #[inline(always)]
    pub fn derivative_lanes(
        q: &Lanes,
        coupling: &CouplingLanes,
        p: &NetworkInputs,
        gates: Option<&[Gate; LEG_COUNT]>,
    ) -> Lanes {
        // Eq. (3) for every leg first, so that its exp calls (which clobber
        // every floating-point register) do not interrupt the rest.
        let omega: [f64; LEG_COUNT] = std::array::from_fn(|i| frequency_saturated(q.z[i], p));
        let radial: [f64; LEG_COUNT] = std::array::from_fn(|i| {
            let mu = p.amplitude[i] * p.amplitude[i];
            p.alpha * (mu - (q.x[i] * q.x[i] + q.z[i] * q.z[i]))
        });
        let mut d = Lanes {
            x: std::array::from_fn(|i| radial[i] * q.x[i] - omega[i] * q.z[i]),
            z: std::array::from_fn(|i| radial[i] * q.z[i] + omega[i] * q.x[i]),
        };
        if p.coupling_gain != 0.0 {
            // Σ_{j≠i} (s_ij R(θ_ij) q_j − q_i), in the order of j: the diagonal
            // of `coupling` is zero, and adding its ±0 leaves the sum as it is.
            let n = -((LEG_COUNT - 1) as f64);
            let mut c = Lanes {
                x: q.x.map(|x| x * n),
                z: q.z.map(|z| z * n),
            };
            for j in 0..LEG_COUNT {
                let (re, im, xj, zj) = (&coupling.re[j], &coupling.im[j], q.x[j], q.z[j]);
                for i in 0..LEG_COUNT {
                    c.x[i] += re[i] * xj - im[i] * zj;
                    c.z[i] += im[i] * xj + re[i] * zj;
                }
            }
            for i in 0..LEG_COUNT {
                d.x[i] += c.x[i] * p.coupling_gain;
                d.z[i] += c.z[i] * p.coupling_gain;
            }
        }
        // Contact feedback (super::feedback): a held oscillator keeps its
        // phase (radial term only); rule 3 pushes ż toward stance.
        if let Some(gates) = gates {
            for (i, gate) in gates.iter().enumerate() {
                if gate.hold {
                    d.x[i] = radial[i] * q.x[i];
                    d.z[i] = radial[i] * q.z[i];
                } else if gate.push != 0.0 {
                    d.z[i] += gate.push;
                }
            }
        }
        d
    }

    /// One classical Runge–Kutta step of length `h` (s), and the gait blend's progress.
    /// `coupling` is [`Network::coupling`] at the start of the step, `k1` the
    /// derivative there when the caller has it already (the same value, computed once).
    #[inline(always)]
    pub fn step(
        &mut self,
        h: f64,
        p: &NetworkInputs,
        coupling: &CouplingLanes,
        gait_transition_time: f64,
        gates: Option<&[Gate; LEG_COUNT]>,
        k1: Option<&Lanes>,
    ) {
        let q0 = Lanes::of(&self.q);
        let g = gates;
        let k1 = match k1 {
            Some(k) => *k,
            None => Self::derivative_lanes(&q0, coupling, p, g),
        };
        let k2 = Self::derivative_lanes(&q0.plus_scaled(&k1, 0.5 * h), coupling, p, g);
        let k3 = Self::derivative_lanes(&q0.plus_scaled(&k2, 0.5 * h), coupling, p, g);
        let k4 = Self::derivative_lanes(&q0.plus_scaled(&k3, h), coupling, p, g);
        let rk4 = |q: f64, a: f64, b: f64, c: f64, d: f64| q + (a + (b + c) * 2.0 + d) * (h / 6.0);
        for i in 0..LEG_COUNT {
            self.q[i] = Vector2::new(
                rk4(q0.x[i], k1.x[i], k2.x[i], k3.x[i], k4.x[i]),
                rk4(q0.z[i], k1.z[i], k2.z[i], k3.z[i], k4.z[i]),
            );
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
