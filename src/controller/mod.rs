//! The controller of Wu, Shao and Wang, sections II–III, as a plain library
//! with no FMI in it.
//!
//! [`Controller`] holds parameters, the latest inputs and the state; [`Controller::step`]
//! advances it by any step, split into equal internal RK4 substeps of at most
//! [`Params::max_step_s`], so that the result does not depend on the caller's
//! step; [`Controller::outputs`] computes the joint commands and PD torques.

pub mod atan;
pub mod codec;
pub mod cpg;
pub mod feedback;
pub mod kinematics;
pub mod params;
pub mod reflex;
pub mod stance;
pub mod table;
pub mod transition;

use std::fmt;

pub use codec::StateDecodeError;
pub use cpg::Network;
pub use params::{ConfigError, INPUTS, Inputs, InvalidValue, PARAMS, Params, Range, ranges};
pub use transition::MediumValue;

/// The oscillators start at this share of their amplitude (see [`Network::new`]):
/// the first hip command is at most 5 % of the amplitude away from the posture.
pub const START_RADIUS_SHARE: f64 = 0.05;

/// Number of legs.
pub const LEG_COUNT: usize = 4;
/// Number of driven joints (hip pitch and knee of each leg).
pub const JOINT_COUNT: usize = 8;

/// A leg, in the contract's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Leg {
    LF = 0,
    RF = 1,
    LH = 2,
    RH = 3,
}

impl Leg {
    pub const ALL: [Leg; LEG_COUNT] = [Leg::LF, Leg::RF, Leg::LH, Leg::RH];

    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Leg::LF => "LF",
            Leg::RF => "RF",
            Leg::LH => "LH",
            Leg::RH => "RH",
        }
    }

    #[must_use]
    pub const fn is_left(self) -> bool {
        matches!(self, Leg::LF | Leg::LH)
    }

    #[must_use]
    pub const fn is_front(self) -> bool {
        matches!(self, Leg::LF | Leg::RF)
    }
}

/// A driven joint of a leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Joint {
    Hip = 0,
    Knee = 1,
}

impl Joint {
    pub const ALL: [Joint; 2] = [Joint::Hip, Joint::Knee];

    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Joint::Hip => "hip",
            Joint::Knee => "knee",
        }
    }
}

/// Index of a joint in every 8-vector: LF.hip, LF.knee, RF.hip, …, RH.knee.
#[must_use]
pub const fn joint_index(leg: Leg, joint: Joint) -> usize {
    leg as usize * 2 + joint as usize
}

/// The contract's name of joint `index`, e.g. `"RF.knee"`.
#[must_use]
pub fn joint_name(index: usize) -> String {
    format!(
        "{}.{}",
        Leg::ALL[index / 2].name(),
        Joint::ALL[index % 2].name()
    )
}

/// A gait, by the FMU's enumeration values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Gait {
    Walk = 1,
    Trot = 2,
    Pace = 3,
    Bound = 4,
}

impl Gait {
    pub const ALL: [Gait; 4] = [Gait::Walk, Gait::Trot, Gait::Pace, Gait::Bound];

    /// Lag of each leg's cycle behind LF, as a fraction of the period, in leg
    /// order LF, RF, LH, RH: leg i reaches its hip maximum lag_i·T after LF.
    #[must_use]
    pub const fn lags(self) -> [f64; LEG_COUNT] {
        match self {
            Gait::Walk => [0.0, 0.5, 0.75, 0.25],
            Gait::Trot => [0.0, 0.5, 0.5, 0.0],
            Gait::Pace => [0.0, 0.5, 0.0, 0.5],
            Gait::Bound => [0.0, 0.0, 0.5, 0.5],
        }
    }

    /// The gait of enumeration value `value` (1..=4).
    pub fn from_value(value: i64) -> Result<Self, ConfigError> {
        match value {
            1 => Ok(Gait::Walk),
            2 => Ok(Gait::Trot),
            3 => Ok(Gait::Pace),
            4 => Ok(Gait::Bound),
            other => Err(ConfigError::Gait(other)),
        }
    }

    /// What a user choosing the gait should know: the pace is not held by the
    /// paper's robot as co-simulated, the bound not with the paper's CPG alone
    /// (docs/walking.md, "The bound and the pace"); the FMU's description and
    /// log carry it.
    #[must_use]
    pub const fn caveat(self) -> Option<&'static str> {
        match self {
            Gait::Walk | Gait::Trot => None,
            Gait::Pace => Some(
                "a robot whose legs swing only fore and aft (no hip abduction, as the paper's) \
                 cannot turn its trunk about the line through one side's feet: the co-simulated robot \
                 rolls over it, hops at under half its speed at T 0.3-0.4 s and falls or goes \
                 backwards at longer periods (docs/walking.md, \"The bound and the pace\")",
            ),
            Gait::Bound => Some(
                "with the paper's CPG alone the co-simulated robot pitches over its support pair, lands \
                 its swing feet early and goes backwards or falls; it bounds forward at T 0.4-0.8 s with \
                 its feet gathered under the trunk (hind hip medium values +0.4 rad, front -0.1 rad from \
                 the initial posture), a low swing (kneeSwing 0.15 rad) and gentle steering, and below \
                 T 0.5 s crouched instead (hind knee medium values +0.23 rad, hind hips +0.39 rad, \
                 kneeSwing 0.13 rad, kneeSwingExponent 3.7) (docs/walking.md, \"The bound and the pace\")",
            ),
        }
    }

    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Gait::Walk => "walk",
            Gait::Trot => "trot",
            Gait::Pace => "pace",
            Gait::Bound => "bound",
        }
    }
}

/// The whole dynamic state, as plain data. With [`Params`] and [`Inputs`] it
/// is everything a [`Controller`] is; [`Controller::encode`] writes all three.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time since the start, s.
    pub time_s: f64,
    /// The oscillators and the gait blend.
    pub network: Network,
    /// y and ẏ of eq. (6) per joint.
    pub medium: [MediumValue; JOINT_COUNT],
    /// The gait last asked for (the target of a gait blend in progress).
    pub gait: Gait,
    /// L_org of eq. (8) per leg: the leg length of the initial posture, m.
    pub l_org_m: [f64; LEG_COUNT],
    /// Whether eq. (8) was clamped for each leg in the last internal step.
    pub amplitude_clamped: [bool; LEG_COUNT],
    /// The two stages of the pitch low-pass filter of the bias compensation, rad.
    pub pitch_filter: [f64; 2],
    /// The contact feedback's state per leg ([`feedback`]).
    pub contact: [feedback::Hold; LEG_COUNT],
    /// w_i of the levelling reflex per leg ([`reflex`]): follows the commanded
    /// stance (1) and swing (0); held at 0 while `levelling` is off.
    pub levelling_weight: [f64; LEG_COUNT],
    /// s_i of the touch-down search per leg ([`reflex`]), m: how far the foot
    /// reaches below its commanded height; held at 0 while `touchdownSearch` is off.
    pub search_m: [f64; LEG_COUNT],
}

/// What the controller puts out after a step.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Outputs {
    /// Joint angle commands, rad.
    pub command_rad: [f64; JOINT_COUNT],
    /// Their time derivatives (with the measured pitch held constant), rad/s.
    pub command_rate_rad_s: [f64; JOINT_COUNT],
    /// PD torques toward the commands, saturated at the torque limit, N·m.
    pub torque_nm: [f64; JOINT_COUNT],
    /// Medium values y of eq. (6), rad.
    pub medium_rad: [f64; JOINT_COUNT],
    /// Oscillator states x_i, z_i, rad.
    pub x: [f64; LEG_COUNT],
    pub z: [f64; LEG_COUNT],
    /// Hip oscillation amplitude in effect, √μ_ic (with steering), rad.
    pub amplitude_rad: [f64; LEG_COUNT],
    /// L_cur: leg length from the knee medium value, m.
    pub leg_length_m: [f64; LEG_COUNT],
    /// z_i > 0.
    pub stance: [bool; LEG_COUNT],
    /// Eq. (8) was clamped (see [`kinematics::AdjustedAmplitude::clamped`]).
    pub amplitude_clamped: [bool; LEG_COUNT],
    /// The pitch the bias compensation subtracts from the hip commands (the
    /// filtered measured pitch, or the posture pitch with
    /// `posturePitchCompensation`; 0 with the compensation off), rad.
    pub compensation_pitch_rad: f64,
    /// The oscillator is held at a switch by the contact feedback.
    pub held: [bool; LEG_COUNT],
    /// e_i of the levelling reflex: how far the foot is lowered (negative:
    /// raised) for the roll, m; 0 with `levelling` off.
    pub levelling_offset_m: [f64; LEG_COUNT],
    /// The sway's roll reference the levelling reflex rolls the trunk to
    /// ([`reflex::sway_roll`]), rad; 0 with `swayRoll` 0 or `levelling` off.
    pub sway_roll_rad: f64,
    /// s_i of the touch-down search: how far the foot reaches below its
    /// commanded height, m; 0 with `touchdownSearch` off.
    pub search_depth_m: [f64; LEG_COUNT],
}

/// What happened during a step that a caller may want to report.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StepReport {
    /// Legs whose amplitude adjustment became clamped during this step.
    pub clamp_started: [bool; LEG_COUNT],
}

/// A step that could not be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// The step size was not finite and positive.
    BadStepSize(f64),
    /// The state became non-finite (cannot happen for valid parameters; kept
    /// so that it is reported rather than propagated).
    NonFinite { time_s: f64 },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadStepSize(h) => {
                write!(f, "step size {h} s is invalid: it must be finite and > 0")
            }
            Self::NonFinite { time_s } => write!(
                f,
                "the controller state became non-finite at t = {time_s} s"
            ),
        }
    }
}

impl std::error::Error for StepError {}

/// Values derived from parameters and inputs, kept between steps for speed.
/// Not part of the state: it is rebuilt whenever it may be stale, and each
/// value is a pure function of what it is keyed on, so a controller with an
/// empty cache (new, decoded, cloned) computes the same bits.
#[derive(Clone, Debug)]
struct Cache {
    /// λ and e^{−λh} of eq. (6) per joint.
    decay: Decay,
    /// (τ, h, 1 − e^{−h/τ}) of the pitch filter.
    pitch_gain: (f64, f64, f64),
    /// (ω_swing, ω_stance, [`cpg::swing_floor`]).
    swing_floor: (f64, f64, f64),
    /// Eq. (8) per leg at the knee medium value it was computed for.
    legs: [Option<LegAmplitude>; LEG_COUNT],
    /// Eq. (8)'s sin √μ and sin amplitudeLimit.
    sines: Eq8Sines,
    /// What depends on the current state alone, computed once per internal
    /// step and shared by the next step and by [`Controller::outputs`].
    derived: Option<Derived>,
    /// The constant parts of the coupling rotations; keyed on the phase
    /// offsets and frequencies, so kept across parameter changes. Boxed: it is
    /// large, and allocated once per controller, not per step.
    table: Box<cpg::CouplingTable>,
}

/// λ = T_c/T and e^{−λh} of eq. (6) for every joint, keyed on T_c, h and
/// the transition times together: one comparison per substep, and the
/// joints' updates are then plain arithmetic.
#[derive(Clone, Copy, Debug)]
struct Decay {
    key: (f64, f64, [f64; JOINT_COUNT]),
    lambda: [f64; JOINT_COUNT],
    decay: [f64; JOINT_COUNT],
}

impl Decay {
    /// NaN keys match nothing.
    const INVALID: Self = Self {
        key: (f64::NAN, f64::NAN, [f64::NAN; JOINT_COUNT]),
        lambda: [f64::NAN; JOINT_COUNT],
        decay: [f64::NAN; JOINT_COUNT],
    };

    /// The values for `tc`, `h` and `transition_time_s`, recomputed if they changed.
    #[inline(always)]
    fn of(&mut self, tc: f64, h: f64, transition_time_s: &[f64; JOINT_COUNT]) -> &Self {
        if self.key != (tc, h, *transition_time_s) {
            *self = Self::new(tc, h, transition_time_s);
        }
        self
    }

    #[cold]
    #[inline(never)]
    fn new(tc: f64, h: f64, transition_time_s: &[f64; JOINT_COUNT]) -> Self {
        let lambda = transition_time_s.map(|t| transition::rate(tc, t));
        Self {
            key: (tc, h, *transition_time_s),
            lambda,
            decay: lambda.map(|l| transition::decay(l, h)),
        }
    }
}

/// L_cur and eq. (8) of one leg for one knee medium value (with the
/// parameters of the cache: cleared when they change).
#[derive(Clone, Copy, Debug)]
struct LegAmplitude {
    knee_rad: f64,
    length_m: f64,
    adjusted: kinematics::AdjustedAmplitude,
}

/// sin √μ and sin(limit) of eq. (8), keyed on √μ and the limit (they change
/// only with the parameters, while eq. (8) is evaluated every substep).
#[derive(Clone, Copy, Debug, Default)]
struct Eq8Sines {
    key: Option<(f64, f64)>,
    sines: (f64, f64),
}

impl Eq8Sines {
    /// (sin `amplitude`, sin `limit`).
    #[inline(always)]
    fn of(&mut self, amplitude: f64, limit: f64) -> (f64, f64) {
        if self.key != Some((amplitude, limit)) {
            *self = Self {
                key: Some((amplitude, limit)),
                sines: sines(amplitude, limit),
            };
        }
        self.sines
    }
}

/// Out of line, so that the compiler does not hoist the two sin calls out of
/// the branch that needs them (it may: they are pure).
#[inline(never)]
#[cold]
fn sines(a: f64, b: f64) -> (f64, f64) {
    (a.sin(), b.sin())
}

/// Quantities that follow from the state (and a few inputs) at one instant.
#[derive(Clone, Debug)]
struct Derived {
    amplitude: [f64; LEG_COUNT],
    clamped: [bool; LEG_COUNT],
    coupling: cpg::CouplingLanes,
    /// The network's derivative at the state without contact feedback: k1 of
    /// the next RK4 step and the rates of [`Controller::outputs`], computed once.
    rate: cpg::Lanes,
}

impl Derived {
    /// A slot before its first [`Controller::refresh_derived`].
    fn empty() -> Self {
        Self {
            amplitude: [0.0; LEG_COUNT],
            clamped: [false; LEG_COUNT],
            coupling: cpg::CouplingLanes::default(),
            rate: cpg::Lanes::default(),
        }
    }
}

impl Cache {
    fn invalid() -> Self {
        let mut cache = Self {
            decay: Decay::INVALID,
            pitch_gain: (f64::NAN, f64::NAN, f64::NAN),
            swing_floor: (f64::NAN, f64::NAN, f64::NAN),
            legs: [None; LEG_COUNT],
            sines: Eq8Sines::default(),
            derived: None,
            // NaN keys match nothing: the first step fills it.
            table: Box::new(cpg::CouplingTable::new(
                [f64::NAN; LEG_COUNT],
                f64::NAN,
                f64::NAN,
            )),
        };
        cache.invalidate();
        cache
    }

    /// Forgets everything that depends on the parameters (the table, keyed
    /// on what it depends on, does not need to).
    fn invalidate(&mut self) {
        self.decay = Decay::INVALID;
        self.pitch_gain = (f64::NAN, f64::NAN, f64::NAN);
        self.swing_floor = (f64::NAN, f64::NAN, f64::NAN);
        self.legs = [None; LEG_COUNT];
        self.derived = None;
    }
}

/// The CPG controller with COG adjustment.
#[derive(Clone, Debug)]
pub struct Controller {
    params: Params,
    inputs: Inputs,
    state: State,
    cache: Cache,
}

impl PartialEq for Controller {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params && self.inputs == other.inputs && self.state == other.state
    }
}

impl Controller {
    /// A controller at t = 0 in the posture of `inputs.target_rad` (which is
    /// also the initial medium value, at rest), with the oscillators at the
    /// gait's phases on 5 % of their amplitude, from which they grow to their
    /// limit cycles (about 1.5 s with the defaults). L_org of eq. (8) is taken
    /// from this initial posture.
    pub fn new(params: Params, inputs: Inputs) -> Result<Self, ConfigError> {
        params.validate()?;
        inputs.validate()?;
        params::check_stiffness(&params, &inputs)?;
        let medium = inputs.target_rad.map(MediumValue::at_rest);
        let l_org_m = std::array::from_fn(|leg| {
            kinematics::leg_length(
                params.thigh_length_m,
                params.shank_length_m,
                medium[leg * 2 + Joint::Knee as usize].y,
            )
        });
        let mut controller = Self {
            state: State {
                time_s: 0.0,
                network: Network::new(
                    inputs.effective_gait(),
                    [0.0; LEG_COUNT],
                    inputs.omega_swing_rad_s,
                    inputs.omega_stance_rad_s,
                    0.0,
                ),
                medium,
                gait: inputs.effective_gait(),
                l_org_m,
                amplitude_clamped: [false; LEG_COUNT],
                pitch_filter: [inputs.pitch_rad; 2],
                contact: [feedback::Hold::default(); LEG_COUNT],
                levelling_weight: [0.0; LEG_COUNT],
                search_m: [0.0; LEG_COUNT],
            },
            params,
            inputs,
            cache: Cache::invalid(),
        };
        let (amplitude, clamped) = controller.amplitudes();
        controller.state.network = Network::new(
            controller.inputs.effective_gait(),
            amplitude,
            controller.inputs.omega_swing_rad_s,
            controller.inputs.omega_stance_rad_s,
            START_RADIUS_SHARE,
        );
        controller.state.amplitude_clamped = clamped;
        Ok(controller)
    }

    #[must_use]
    pub fn params(&self) -> &Params {
        &self.params
    }

    #[must_use]
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    #[must_use]
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Time since the start, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.state.time_s
    }

    /// Replaces the inputs after validating them; nothing changes on error.
    /// A new gait starts a smooth transition of the phase lags.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), ConfigError> {
        inputs.validate()?;
        params::check_stiffness(&self.params, &inputs)?;
        let gait = inputs.effective_gait();
        if gait != self.state.gait {
            self.state.network.change_gait(gait);
            self.state.gait = gait;
        }
        // Amplitudes and coupling rotations depend on these inputs only.
        if gait != self.inputs.effective_gait()
            || inputs.steer != self.inputs.steer
            || inputs.omega_swing_rad_s != self.inputs.omega_swing_rad_s
            || inputs.omega_stance_rad_s != self.inputs.omega_stance_rad_s
        {
            self.cache.derived = None;
        }
        self.inputs = inputs;
        Ok(())
    }

    /// Replaces the parameters after validating them; nothing changes on
    /// error. The state carries on (the switches may be flipped at any time).
    pub fn set_params(&mut self, params: Params) -> Result<(), ConfigError> {
        params.validate()?;
        params::check_stiffness(&params, &self.inputs)?;
        self.params = params;
        self.cache.invalidate();
        Ok(())
    }

    /// Hip amplitude in effect per leg, rad, and whether eq. (8) was clamped:
    /// √μ, or √μ_ic of eq. (8) from the knee medium value, times the steering
    /// factor, limited to `amplitude_limit_rad`.
    #[must_use]
    pub fn amplitudes(&self) -> ([f64; LEG_COUNT], [bool; LEG_COUNT]) {
        let (mut legs, mut sines) = (self.cache.legs, self.cache.sines);
        amplitudes(
            &self.params,
            &self.inputs,
            &self.state,
            &mut legs,
            &mut sines,
        )
    }

    /// L_cur of leg `leg` from its knee medium value, m.
    #[must_use]
    fn leg_length(&self, leg: usize) -> f64 {
        let knee = self.state.medium[leg * 2 + Joint::Knee as usize].y;
        match self.cache.legs[leg] {
            Some(c) if c.knee_rad == knee => c.length_m,
            _ => {
                kinematics::leg_length(self.params.thigh_length_m, self.params.shank_length_m, knee)
            }
        }
    }

    /// Advances by `h` seconds with the current inputs held constant, in equal
    /// substeps of at most `max_step_s`. On error the state is unchanged.
    ///
    /// On an x86-64 CPU with AVX2 the same code runs compiled for it
    /// (`step_avx2`), else for the baseline: the same bits.
    pub fn step(&mut self, h: f64) -> Result<StepReport, StepError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `step_avx2` needs no more than AVX2, which this CPU has
            // (checked just above; the check is a load of a cached flag).
            return unsafe { self.step_avx2(h) };
        }
        self.step_baseline(h)
    }

    /// [`Controller::step`] compiled for AVX2, to which everything a step
    /// runs is inlined ([`Controller::substep`] and below): the four legs'
    /// lanes of eqs. (1)–(5) then fill one 256-bit register rather than two
    /// 128-bit ones, which takes a quarter fewer instructions per step
    /// (`benches/callgrind.sh`). The operations, and so the results, are those
    /// of the baseline code, bit for bit (tested): no fused multiply-add, which
    /// AVX2 does not include and Rust would not contract to anyway.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn step_avx2(&mut self, h: f64) -> Result<StepReport, StepError> {
        self.step_baseline(h)
    }

    /// [`Controller::step`] for the baseline instruction set (and, inlined,
    /// the body of [`Controller::step_avx2`]).
    #[inline(always)]
    fn step_baseline(&mut self, h: f64) -> Result<StepReport, StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::BadStepSize(h));
        }
        // The 1e-9 keeps an exact multiple of max_step (1 ms = 2 × 0.5 ms) from
        // rounding up to one substep more.
        let n = ((h / self.params.max_step_s) - 1e-9).ceil().max(1.0) as usize;
        let hs = h / n as f64;
        let before = self.state.clone();
        let was_clamped = self.state.amplitude_clamped;
        let mut report = StepReport::default();
        for _ in 0..n {
            self.substep(hs);
            for ((started, &now), &was) in report
                .clamp_started
                .iter_mut()
                .zip(&self.state.amplitude_clamped)
                .zip(&was_clamped)
            {
                *started |= now && !was;
            }
        }
        self.state.time_s = before.time_s + h;
        // v·0 is 0 for a finite v and NaN otherwise: the sum is 0 exactly
        // when every value is finite, without a branch per value.
        let mut zero = 0.0;
        for q in &self.state.network.q {
            zero += q.x * 0.0 + q.y * 0.0;
        }
        for m in &self.state.medium {
            zero += m.y * 0.0 + m.v * 0.0;
        }
        let finite = zero == 0.0;
        if !finite {
            self.state = before;
            return Err(StepError::NonFinite {
                time_s: self.state.time_s,
            });
        }
        Ok(report)
    }

    /// The network's constant inputs over a substep, with the amplitudes `amplitude`.
    #[must_use]
    #[inline(always)]
    fn network_inputs(&self, amplitude: [f64; LEG_COUNT]) -> cpg::NetworkInputs {
        let (ws, wt) = (
            self.inputs.omega_swing_rad_s,
            self.inputs.omega_stance_rad_s,
        );
        let f = self.cache.swing_floor;
        cpg::NetworkInputs {
            alpha: self.params.alpha,
            b: self.params.b,
            coupling_gain: self.params.coupling_gain,
            omega_swing: ws,
            omega_stance: wt,
            amplitude,
            swing_floor: if f.0 == ws && f.1 == wt {
                f.2
            } else {
                cpg::swing_floor(ws, wt)
            },
        }
    }

    /// [`Derived`] for the current state, with the caches' help, written in
    /// place (it is a few hundred bytes: no copy per substep).
    #[inline(always)]
    fn refresh_derived(&mut self) {
        let (ws, wt) = (
            self.inputs.omega_swing_rad_s,
            self.inputs.omega_stance_rad_s,
        );
        if self.cache.swing_floor.0 != ws || self.cache.swing_floor.1 != wt {
            self.cache.swing_floor = (ws, wt, cpg::swing_floor(ws, wt));
        }
        let (amplitude, clamped) = amplitudes(
            &self.params,
            &self.inputs,
            &self.state,
            &mut self.cache.legs,
            &mut self.cache.sines,
        );
        let p = self.network_inputs(amplitude);
        let net = &self.state.network;
        // Outside gait transitions the offsets are constant: the table's case.
        let table = if net.blend >= 1.0 {
            let offsets = net.offsets();
            if !self.cache.table.is_for(&offsets, ws, wt) {
                *self.cache.table = cpg::CouplingTable::new(offsets, ws, wt);
            }
            Some(&mut *self.cache.table)
        } else {
            None
        };
        let d = self.cache.derived.get_or_insert_with(Derived::empty);
        net.coupling_into(&amplitude, ws, wt, table, &mut d.coupling);
        d.rate = Network::derivative_lanes(&cpg::Lanes::of(&net.q), &d.coupling, &p, None);
        d.amplitude = amplitude;
        d.clamped = clamped;
    }

    /// [`Derived`] for the current state without writing the caches (for
    /// `&self`): the same bits as [`Controller::refresh_derived`].
    #[must_use]
    fn derived_uncached(&self) -> Derived {
        let mut c = self.clone();
        c.refresh_derived();
        c.cache.derived.take().unwrap_or_else(Derived::empty)
    }

    #[inline(always)]
    fn substep(&mut self, h: f64) {
        if self.cache.derived.is_none() {
            self.refresh_derived();
        }
        let (amplitude, clamped) = self
            .cache
            .derived
            .as_ref()
            .map_or(([0.0; LEG_COUNT], [false; LEG_COUNT]), |d| {
                (d.amplitude, d.clamped)
            });
        self.state.amplitude_clamped = clamped;
        // The reflexes' states from the oscillators at the start of the substep.
        self.reflex_step(h);
        let p = self.network_inputs(amplitude);
        // θ_ij from the state at the start of the substep, held over its RK4 stages.
        if self.params.contact_feedback {
            let coupling = self
                .cache
                .derived
                .as_ref()
                .map_or_else(cpg::CouplingLanes::default, |d| d.coupling);
            self.network_step_with_feedback(h, &p, &coupling);
        } else {
            // The cache and the state are disjoint: the coupling and k1 are read in place.
            if let Some(d) = &self.cache.derived {
                self.state.network.step(
                    h,
                    &p,
                    &d.coupling,
                    self.params.gait_transition_time_s,
                    None,
                    Some(&d.rate),
                );
            }
            for c in &mut self.state.contact {
                c.held = false;
                c.held_s = 0.0;
            }
        }
        let d = self
            .cache
            .decay
            .of(self.params.tc, h, &self.inputs.transition_time_s);
        for (j, m) in self.state.medium.iter_mut().enumerate() {
            *m = m.advanced(self.inputs.target_rad[j], d.lambda[j], h, d.decay[j]);
        }
        // The pitch filter: two cascaded first-order stages, each exact for a
        // pitch held over the substep.
        let tau = self.params.pitch_filter_time_s;
        if tau > 0.0 {
            let g = &mut self.cache.pitch_gain;
            if g.0 != tau || g.1 != h {
                *g = (tau, h, -(-h / tau).exp_m1());
            }
            let k = g.2;
            let f = &mut self.state.pitch_filter;
            f[0] += k * (self.inputs.pitch_rad - f[0]);
            f[1] += k * (f[0] - f[1]);
        } else {
            self.state.pitch_filter = [self.inputs.pitch_rad; 2];
        }
        self.refresh_derived();
    }

    /// Advances the levelling weights and the search reaches by `h`, with the
    /// commanded stance, sweep and foot forces held over it (both exact then:
    /// the weight's exponential, the reach's capped linear growth or
    /// exponential release). A reflex switched off is held at 0.
    #[inline(always)]
    fn reflex_step(&mut self, h: f64) {
        let p = &self.params;
        let q = &self.state.network.q;
        if p.levelling {
            let k = -(-h / p.levelling_blend_time_s).exp_m1();
            for (w, q) in self.state.levelling_weight.iter_mut().zip(q) {
                let stance = if q.y > 0.0 { 1.0 } else { 0.0 };
                *w += k * (stance - *w);
            }
        } else {
            self.state.levelling_weight = [0.0; LEG_COUNT];
        }
        if p.touchdown_search {
            let law = p.search_law();
            let step = law.step(h);
            for ((s, q), &f) in self
                .state
                .search_m
                .iter_mut()
                .zip(q)
                .zip(&self.inputs.foot_force_n)
            {
                let search = reflex::Search::of(
                    q.y > 0.0,
                    q.x > 0.0 || p.search_whole_stance,
                    f,
                    p.search_force_n,
                );
                *s = search.advanced(*s, &law, &step);
            }
        } else {
            self.state.search_m = [0.0; LEG_COUNT];
        }
    }

    /// Whether each foot is loaded (force above `loadThreshold`).
    fn loaded(&self) -> [bool; LEG_COUNT] {
        std::array::from_fn(|i| self.inputs.foot_force_n[i] > self.params.load_threshold_n)
    }

    /// The gates of the contact feedback for the current state (holds as
    /// stored, rule 3's push from the current forces).
    fn gates(&self) -> [feedback::Gate; LEG_COUNT] {
        let loaded = self.loaded();
        std::array::from_fn(|i| {
            let held = self.state.contact[i].held;
            feedback::Gate {
                hold: held,
                push: if held {
                    0.0
                } else {
                    feedback::push(
                        &self.state.network.q[i],
                        loaded[i],
                        self.params.touchdown_rate_rad_s,
                    )
                },
            }
        })
    }

    /// One internal step of the oscillators with the contact feedback of
    /// [`feedback`]: holds that go on are re-checked; then the step is taken,
    /// and if it carries a leg across a switch at which it must be held, the
    /// step is taken again with that leg held (repeated, at most once per leg).
    fn network_step_with_feedback(
        &mut self,
        h: f64,
        p: &cpg::NetworkInputs,
        coupling: &cpg::CouplingLanes,
    ) {
        let loaded = self.loaded();
        let max_hold = self.params.max_hold_time_s;
        for (c, &l) in self.state.contact.iter_mut().zip(&loaded) {
            c.loaded_once |= l;
        }
        // Holds in progress: go on while their rule holds and time is left.
        for ((c, q), &l) in self
            .state
            .contact
            .iter_mut()
            .zip(&self.state.network.q)
            .zip(&loaded)
        {
            if c.held {
                c.held =
                    feedback::Switch::ahead(q.y).holds(l, c.loaded_once) && c.held_s < max_hold;
            }
        }
        let mut gates = self.gates();
        let start = self.state.network.clone();
        let gtt = self.params.gait_transition_time_s;
        // Each repetition holds one more leg: at most LEG_COUNT repetitions.
        loop {
            self.state
                .network
                .step(h, p, coupling, gtt, Some(&gates), None);
            let mut again = false;
            for i in 0..LEG_COUNT {
                let c = &self.state.contact[i];
                if gates[i].hold {
                    continue;
                }
                let crossed = feedback::Switch::crossed(start.q[i].y, self.state.network.q[i].y);
                if let Some(switch) = crossed
                    && switch.holds(loaded[i], c.loaded_once)
                    && c.held_s < max_hold
                {
                    gates[i] = feedback::Gate {
                        hold: true,
                        push: 0.0,
                    };
                    again = true;
                }
            }
            if !again {
                break;
            }
            self.state.network = start.clone();
        }
        let q = &self.state.network.q;
        for (i, (c, gate)) in self.state.contact.iter_mut().zip(&gates).enumerate() {
            c.held = gate.hold;
            if c.held {
                c.held_s += h;
            } else if feedback::Switch::crossed(start.q[i].y, q[i].y).is_some() {
                c.held_s = 0.0;
            }
        }
    }

    /// Joint commands, their rates and the PD torques from the current state
    /// and inputs.
    ///
    /// hip = y_hip + x_i − pitch (the pitch term with bias compensation on,
    /// low-passed over `pitch_filter_time_s`);
    /// knee = y_knee + kneeSwing·min(1, max(0, −z_i/A_i))ⁿ: flexed in swing
    /// (z < 0), at its medium value in stance. Torque = clamp(kp·(q_cmd − q) +
    /// kd·(q̇_cmd − q̇), ±torqueLimit).
    ///
    /// Switchable additions, each off by default: the constant-speed sweep in
    /// place of x; the posture pitch in place of the measured one
    /// ([`reflex::posture_pitch`]); and the knee and hip corrections of the
    /// leg's inverse kinematics for the stance-height compensation
    /// ([`stance::height_correction`]) and the leg-length reflexes, which
    /// lower the foot by e_i + s_i ([`reflex`], [`stance::offset_correction`]),
    /// in stance and swing alike (the swing flexion rides on top). The rates
    /// hold the measured pitch and roll constant.
    ///
    /// As [`Controller::step`], compiled for AVX2 where the CPU has it.
    #[must_use]
    pub fn outputs(&self) -> Outputs {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `outputs_avx2` needs no more than AVX2, which this CPU
            // has (checked just above).
            return unsafe { self.outputs_avx2() };
        }
        self.outputs_baseline()
    }

    /// [`Controller::outputs`] compiled for AVX2 (see [`Controller::step_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn outputs_avx2(&self) -> Outputs {
        self.outputs_baseline()
    }

    /// [`Controller::outputs`] for the baseline instruction set.
    #[inline(always)]
    fn outputs_baseline(&self) -> Outputs {
        let p = &self.params;
        let computed;
        let Derived {
            amplitude,
            clamped,
            coupling,
            rate,
        } = match &self.cache.derived {
            Some(d) => d,
            None => {
                computed = self.derived_uncached();
                &computed
            }
        };
        let (amplitude, clamped) = (*amplitude, *clamped);
        // Without the feedback's gates the rates are the derivative the next
        // step starts from, computed once.
        let gated;
        let dq = if p.contact_feedback {
            let net = self.network_inputs(amplitude);
            gated = Network::derivative_lanes(
                &cpg::Lanes::of(&self.state.network.q),
                coupling,
                &net,
                Some(&self.gates()),
            );
            &gated
        } else {
            rate
        };
        let mut out = Outputs {
            amplitude_rad: amplitude,
            amplitude_clamped: clamped,
            ..Outputs::default()
        };
        // Rhythmic bias compensation (section III-B) subtracts the body pitch.
        // The paper subtracts the measured pitch as it is (pitchFilterTime = 0);
        // by default it is low-passed first, so that the compensation follows the
        // posture's pitch but not the gait's own rocking at the stride frequency,
        // which it would otherwise feed back into every hip (docs/controller.md).
        // With posturePitchCompensation, the pitch the medium values imply on
        // level ground instead ([`reflex::posture_pitch`]).
        // The posture's pitch, once, for the compensation and the levelling reflex.
        let levelling_pitch = p.levelling && p.levelling_pitch_gain > 0.0;
        let posture = (levelling_pitch || (p.bias_compensation && p.posture_pitch_compensation))
            .then(|| {
                reflex::posture_pitch(
                    p.thigh_length_m,
                    p.shank_length_m,
                    &self.state.medium,
                    p.hip_half_length_m,
                )
            });
        let (pitch, pitch_rate) = if !p.bias_compensation {
            (0.0, 0.0)
        } else if let (true, Some(pp)) = (p.posture_pitch_compensation, posture) {
            (pp.pitch_rad, pp.rate_rad_s)
        } else if p.pitch_filter_time_s > 0.0 {
            let f = self.state.pitch_filter;
            (f[1], (f[0] - f[1]) / p.pitch_filter_time_s)
        } else {
            (self.inputs.pitch_rad, 0.0)
        };
        out.compensation_pitch_rad = pitch;
        // The sway's roll reference: the levelling reflex rolls the trunk to it.
        let roll_reference = if p.levelling && p.sway_roll_rad != 0.0 {
            let q = &self.state.network.q;
            reflex::sway_roll(
                p.sway_roll_rad,
                p.sway_lead_rad.sin_cos(),
                &std::array::from_fn(|i| (q[i].x, q[i].y)),
            )
        } else {
            0.0
        };
        out.sway_roll_rad = roll_reference;
        // The levelling reflex's pitch error: the measured pitch against the
        // pitch the posture implies on level ground (0 when the gain is 0).
        let levelling_pitch_error = match posture {
            Some(pp) if levelling_pitch => self.inputs.pitch_rad - pp.pitch_rad,
            _ => 0.0,
        };
        out.held = std::array::from_fn(|i| p.contact_feedback && self.state.contact[i].held);
        for leg in Leg::ALL {
            let i = leg as usize;
            let (hip, knee) = (joint_index(leg, Joint::Hip), joint_index(leg, Joint::Knee));
            let q = self.state.network.q[i];
            out.x[i] = q.x;
            out.z[i] = q.y;
            out.stance[i] = q.y > 0.0;
            out.leg_length_m[i] = self.leg_length(i);
            out.medium_rad[hip] = self.state.medium[hip].y;
            out.medium_rad[knee] = self.state.medium[knee].y;
            // The hip sweep: the paper's x, or the constant-speed sweep.
            let (sweep, sweep_rate) = if p.constant_speed_sweep {
                self.constant_speed_sweep((q.x, q.y), (dq.x[i], dq.z[i]))
            } else {
                (q.x, dq.x[i])
            };
            out.command_rad[hip] = self.state.medium[hip].y + sweep - pitch;
            out.command_rate_rad_s[hip] = self.state.medium[hip].v + sweep_rate - pitch_rate;
            // s = −z/A rises from 0 at lift-off to 1 at mid-swing and back to 0 at
            // touch-down; the flexion is sⁿ (n = kneeSwingExponent).
            let (flex, flex_rate) = if amplitude[i] > 0.0 && q.y < 0.0 {
                let s = -q.y / amplitude[i];
                let n = p.knee_swing_exponent;
                // s^(n−1), with the default n = 2 spared a powf.
                let s_n1 = if n == 2.0 { s } else { s.powf(n - 1.0) };
                if s < 1.0 {
                    (s * s_n1, -n * s_n1 * dq.z[i] / amplitude[i])
                } else {
                    (1.0, 0.0)
                }
            } else {
                (0.0, 0.0)
            };
            // The swing's flexion: the paper's fixed kneeSwing, or scaled to the
            // initial posture's foot lift for the current knee medium value.
            let (swing, swing_rate) = if p.swing_lift_scaling {
                self.scaled_swing(leg, flex, flex_rate)
            } else {
                (p.knee_swing_rad * flex, p.knee_swing_rad * flex_rate)
            };
            out.command_rad[knee] = self.state.medium[knee].y + swing;
            out.command_rate_rad_s[knee] = self.state.medium[knee].v + swing_rate;
            // The leg-length reflexes and the stance-height compensation.
            if p.levelling || p.touchdown_search || p.stance_height_compensation {
                let (e, s, c) = self.leg_corrections(
                    leg,
                    (q.x, q.y),
                    (sweep, sweep_rate),
                    levelling_pitch_error,
                    roll_reference,
                );
                out.levelling_offset_m[i] = e;
                out.search_depth_m[i] = s;
                if let Some(c) = c {
                    out.command_rad[hip] += c.hip_rad;
                    out.command_rate_rad_s[hip] += c.hip_rate_rad_s;
                    out.command_rad[knee] += c.knee_rad;
                    out.command_rate_rad_s[knee] += c.knee_rate_rad_s;
                }
            }
        }
        for j in 0..JOINT_COUNT {
            let tau = p.kp * (out.command_rad[j] - self.inputs.joint_angle_rad[j])
                + p.kd * (out.command_rate_rad_s[j] - self.inputs.joint_velocity_rad_s[j])
                + p.friction_compensation_nm_s * out.command_rate_rad_s[j];
            out.torque_nm[j] = tau.clamp(-p.torque_limit_nm, p.torque_limit_nm);
        }
        out
    }

    /// The constant-speed sweep and its rate for a leg at `q` = (x, z)
    /// moving at `dq` (see [`Controller::outputs`]); out of line, as
    /// [`Controller::leg_corrections`].
    #[inline(never)]
    fn constant_speed_sweep(&self, q: (f64, f64), dq: (f64, f64)) -> (f64, f64) {
        let s = stance::constant_speed_sweep(
            q.0,
            q.1,
            dq.0,
            dq.1,
            self.inputs.omega_stance_rad_s,
            self.inputs.omega_swing_rad_s,
        );
        (s.angle_rad, s.rate_rad_s)
    }

    /// The swing's flexion of leg `leg` and its rate scaled to the initial
    /// posture's foot lift for the current knee medium value, from the
    /// flexion `flex` and its rate (see [`Controller::outputs`]); out of
    /// line, as [`Controller::leg_corrections`].
    #[inline(never)]
    fn scaled_swing(&self, leg: Leg, flex: f64, flex_rate: f64) -> (f64, f64) {
        let p = &self.params;
        let knee = joint_index(leg, Joint::Knee);
        let knee0 = kinematics::knee_for_length(
            p.thigh_length_m,
            p.shank_length_m,
            self.state.l_org_m[leg as usize],
        )
        .unwrap_or(0.0);
        let (g, dg) = stance::swing_lift_gain(
            p.thigh_length_m,
            p.shank_length_m,
            knee0,
            self.state.medium[knee].y,
        );
        (
            p.knee_swing_rad * g * flex,
            p.knee_swing_rad * (g * flex_rate + dg * self.state.medium[knee].v * flex),
        )
    }

    /// The leg-length reflexes ([`reflex`]: the foot lowered by e_i + s_i)
    /// and the stance-height compensation of leg `leg` at `q` = (x, z), with
    /// the hip sweep and its rate (see [`Controller::outputs`]): e_i, s_i and
    /// the correction to add to the leg's commands, if any. Out of line: the
    /// outputs without these options (the default) do not carry their set-up.
    #[inline(never)]
    fn leg_corrections(
        &self,
        leg: Leg,
        q: (f64, f64),
        (sweep, sweep_rate): (f64, f64),
        levelling_pitch_error: f64,
        roll_reference: f64,
    ) -> (f64, f64, Option<stance::LegCommand>) {
        let p = &self.params;
        let i = leg as usize;
        let (hip, knee) = (joint_index(leg, Joint::Hip), joint_index(leg, Joint::Knee));
        let (x, z) = q;
        // The leg-length reflexes ([`reflex`]): the foot lowered by e_i + s_i.
        let stance_now = z > 0.0;
        let (e, e_rate) = if p.levelling {
            let target = reflex::levelling_offset(
                reflex::Tilt {
                    roll_rad: self.inputs.roll_rad,
                    roll_reference_rad: roll_reference,
                    pitch_rad: levelling_pitch_error,
                },
                reflex::hip_y(leg, p.hip_half_width_m),
                reflex::hip_x(leg, p.hip_half_length_m),
                reflex::LevellingGains {
                    roll: p.levelling_gain,
                    pitch: p.levelling_pitch_gain,
                },
                p.levelling_limit_m,
            );
            let w = self.state.levelling_weight[i];
            let w_rate = (f64::from(u8::from(stance_now)) - w) / p.levelling_blend_time_s;
            (w * target, w_rate * target)
        } else {
            (0.0, 0.0)
        };
        let (s, s_rate) = if p.touchdown_search {
            let s = self.state.search_m[i];
            let search = reflex::Search::of(
                stance_now,
                x > 0.0 || p.search_whole_stance,
                self.inputs.foot_force_n[i],
                p.search_force_n,
            );
            (s, search.rate(s, &p.search_law()))
        } else {
            (0.0, 0.0)
        };
        let reflexes = p.levelling || p.touchdown_search;
        if p.stance_height_compensation || reflexes {
            // In stance and swing alike, so that the commands stay continuous.
            let sweep = stance::Sweep {
                hip_medium_rad: self.state.medium[hip].y,
                hip_medium_rate_rad_s: self.state.medium[hip].v,
                knee_medium_rad: self.state.medium[knee].y,
                knee_medium_rate_rad_s: self.state.medium[knee].v,
                oscillation_rad: sweep,
                oscillation_rate_rad_s: sweep_rate,
            };
            let c = if reflexes {
                stance::offset_correction(
                    p.thigh_length_m,
                    p.shank_length_m,
                    &sweep,
                    p.stance_height_compensation,
                    e + s,
                    e_rate + s_rate,
                )
            } else {
                stance::height_correction(p.thigh_length_m, p.shank_length_m, &sweep)
            };
            (e, s, Some(c))
        } else {
            (e, s, None)
        }
    }

    /// The whole controller (parameters, inputs, state) in the portable,
    /// versioned byte format of [`codec`].
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        codec::encode(&self.params, &self.inputs, &self.state)
    }

    /// A controller from bytes written by [`Controller::encode`], on any
    /// platform. Corrupt, truncated or foreign bytes, and decoded values out of
    /// their ranges, are rejected.
    pub fn decode(bytes: &[u8]) -> Result<Self, StateDecodeError> {
        let (params, inputs, state) = codec::decode(bytes)?;
        params.validate().map_err(StateDecodeError::Invalid)?;
        inputs.validate().map_err(StateDecodeError::Invalid)?;
        params::check_stiffness(&params, &inputs).map_err(StateDecodeError::Invalid)?;
        Ok(Self {
            params,
            inputs,
            state,
            cache: Cache::invalid(),
        })
    }
}

/// Hip amplitude in effect per leg, rad, and whether eq. (8) was clamped (see
/// [`Controller::amplitudes`]). `legs` keeps eq. (8) per leg for the knee
/// medium value it was computed at: the leg length's cos and eq. (8)'s sin
/// and arcsin are recomputed only when that value moves.
#[inline(always)]
fn amplitudes(
    p: &Params,
    inputs: &Inputs,
    state: &State,
    legs: &mut [Option<LegAmplitude>; LEG_COUNT],
    sines: &mut Eq8Sines,
) -> ([f64; LEG_COUNT], [bool; LEG_COUNT]) {
    let base = p.mu.sqrt();
    let mut amplitude = [0.0; LEG_COUNT];
    let mut clamped = [false; LEG_COUNT];
    for leg in Leg::ALL {
        let i = leg as usize;
        let mut a = base;
        if p.amplitude_adjustment {
            let knee = state.medium[joint_index(leg, Joint::Knee)].y;
            let adj = match legs[i] {
                Some(c) if c.knee_rad == knee => c.adjusted,
                _ => {
                    let length_m = kinematics::leg_length(p.thigh_length_m, p.shank_length_m, knee);
                    let (sin_base, sin_limit) = sines.of(base, p.amplitude_limit_rad);
                    let adjusted = kinematics::adjusted_amplitude_of_sines(
                        sin_base,
                        state.l_org_m[i],
                        length_m,
                        p.amplitude_limit_rad,
                        sin_limit,
                    );
                    legs[i] = Some(LegAmplitude {
                        knee_rad: knee,
                        length_m,
                        adjusted,
                    });
                    adjusted
                }
            };
            a = adj.amplitude_rad;
            clamped[i] = adj.clamped;
        }
        let steer = if leg.is_left() {
            1.0 - inputs.steer
        } else {
            1.0 + inputs.steer
        };
        a *= steer;
        if a > p.amplitude_limit_rad {
            a = p.amplitude_limit_rad;
            clamped[i] = true;
        }
        amplitude[i] = a;
    }
    (amplitude, clamped)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 build of a step and of the outputs ([`Controller::step_avx2`])
    /// gives the baseline's bits (on a CPU without AVX2 both are the baseline):
    /// a walk with a knee transition, a gait blend to trot, and the contact
    /// feedback and every reflex on.
    #[test]
    fn the_avx2_build_gives_the_baselines_bits() {
        let params = Params {
            contact_feedback: true,
            levelling: true,
            touchdown_search: true,
            stance_height_compensation: true,
            ..Params::default()
        };
        let mut inputs = Inputs::default();
        inputs.target_rad[1] = 1.2;
        let mut fast = Controller::new(params, inputs).expect("valid");
        let mut base = fast.clone();
        for k in 0..3000 {
            if k == 1000 {
                let mut i = fast.inputs().clone();
                i.gait = Gait::Trot;
                i.foot_force_n = [40.0, 0.0, 0.0, 40.0];
                i.roll_rad = 0.03;
                fast.set_inputs(i.clone()).expect("valid");
                base.set_inputs(i).expect("valid");
            }
            fast.step(1e-3).expect("step");
            base.step_baseline(1e-3).expect("step");
            let bits = |o: Outputs| {
                (o.command_rad
                    .iter()
                    .chain(&o.command_rate_rad_s)
                    .chain(&o.torque_nm))
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
            };
            assert_eq!(
                bits(fast.outputs()),
                bits(base.outputs_baseline()),
                "step {k}"
            );
        }
        assert_eq!(fast.encode(), base.encode());
    }
}
