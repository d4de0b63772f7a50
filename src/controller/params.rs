//! Parameters and inputs of the controller, with their valid ranges.
//!
//! Every range is a closed interval `[min, max]` so that it maps one to one
//! onto the `min`/`max` attributes of an FMI variable. Values outside, and any
//! non-finite value, are rejected with an [`InvalidValue`] that names the
//! value and its range.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_6, PI};
use std::fmt;

use super::table::{self, Row, Scope, Value};
use super::{Gait, JOINT_COUNT, LEG_COUNT};

/// A closed interval of valid values, with the unit used in messages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
}

impl Range {
    #[must_use]
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self { min, max, unit }
    }

    /// Whether `value` is finite and inside `[min, max]`.
    #[must_use]
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }

    /// `Ok(value)` when valid, else an error naming `name`.
    pub fn check(&self, name: &str, value: f64) -> Result<f64, InvalidValue> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(InvalidValue {
                name: name.to_owned(),
                value,
                range: *self,
            })
        }
    }
}

/// A value outside its valid range (or not finite).
#[derive(Clone, Debug, PartialEq)]
pub struct InvalidValue {
    pub name: String,
    pub value: f64,
    pub range: Range,
}

impl fmt::Display for InvalidValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` = {} is out of its valid range [{}, {}]{}{}",
            self.name,
            self.value,
            self.range.min,
            self.range.max,
            if self.range.unit.is_empty() { "" } else { " " },
            self.range.unit
        )
    }
}

impl std::error::Error for InvalidValue {}

/// Any error of the controller's validation: one bad value or a bad combination.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    Value(InvalidValue),
    /// A combination of individually valid values that cannot work; the text says why.
    Combination(String),
    /// A gait index outside 1..=4.
    Gait(i64),
    /// An integer outside its range.
    Integer {
        name: String,
        value: i64,
        min: i64,
        max: i64,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Value(e) => e.fmt(f),
            Self::Combination(s) => f.write_str(s),
            Self::Gait(g) => write!(
                f,
                "`gait` = {g} is not a gait: valid are 1 (walk), 2 (trot), 3 (pace), 4 (bound)"
            ),
            Self::Integer {
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "`{name}` = {value} is out of its valid range [{min}, {max}]"
            ),
        }
    }
}

impl std::error::Error for ConfigError {}

impl From<InvalidValue> for ConfigError {
    fn from(e: InvalidValue) -> Self {
        Self::Value(e)
    }
}

/// Valid ranges, one per parameter and input. The FMU's variable table uses
/// these same constants for its `min`/`max` attributes.
pub mod ranges {
    use super::{FRAC_PI_2, PI, Range};
    pub const MU: Range = Range::new(0.0, 1.0, "rad2");
    pub const ALPHA: Range = Range::new(1e-3, 1000.0, "1/(rad2.s)");
    pub const B: Range = Range::new(0.0, 10000.0, "1/rad");
    pub const COUPLING_GAIN: Range = Range::new(0.0, 100.0, "1/s");
    pub const TC: Range = Range::new(1.0, 20.0, "");
    pub const SEGMENT_LENGTH: Range = Range::new(1e-3, 5.0, "m");
    pub const KNEE_SWING: Range = Range::new(0.0, FRAC_PI_2, "rad");
    pub const KP: Range = Range::new(0.0, 1e5, "N.m/rad");
    pub const KD: Range = Range::new(0.0, 1e4, "N.m.s/rad");
    pub const TORQUE_LIMIT: Range = Range::new(1e-3, 1e5, "N.m");
    pub const MAX_STEP: Range = Range::new(1e-5, 1e-2, "s");
    pub const GAIT_TRANSITION_TIME: Range = Range::new(0.0, 60.0, "s");
    pub const AMPLITUDE_LIMIT: Range = Range::new(1e-3, FRAC_PI_2, "rad");
    pub const PITCH_FILTER_TIME: Range = Range::new(0.0, 10.0, "s");
    pub const KNEE_SWING_EXPONENT: Range = Range::new(1.0, 4.0, "");
    pub const LOAD_THRESHOLD: Range = Range::new(0.0, 1e4, "N");
    pub const MAX_HOLD_TIME: Range = Range::new(0.0, 10.0, "s");
    pub const TOUCHDOWN_RATE: Range = Range::new(0.0, 100.0, "rad/s");
    pub const LEVELLING_GAIN: Range = Range::new(0.0, 10.0, "");
    pub const SWAY_ROLL: Range = Range::new(-0.2, 0.2, "rad");
    pub const SWAY_LEAD: Range = Range::new(-3.2, 3.2, "rad");
    pub const LEVELLING_LIMIT: Range = Range::new(0.0, 0.2, "m");
    pub const BLEND_TIME: Range = Range::new(1e-3, 1.0, "s");
    pub const HIP_HALF_WIDTH: Range = Range::new(0.01, 2.0, "m");
    pub const SEARCH_SPEED: Range = Range::new(0.0, 2.0, "m/s");
    pub const SEARCH_DEPTH: Range = Range::new(0.0, 0.2, "m");
    pub const SEARCH_FORCE: Range = Range::new(0.0, 1e4, "N");
    pub const SEARCH_HOLD_TIME: Range = Range::new(0.0, 10.0, "s");
    pub const HIP_HALF_LENGTH: Range = Range::new(0.01, 5.0, "m");

    pub const PITCH: Range = Range::new(-FRAC_PI_2, FRAC_PI_2, "rad");
    pub const ROLL: Range = Range::new(-FRAC_PI_2, FRAC_PI_2, "rad");
    pub const JOINT_ANGLE: Range = Range::new(-2.0 * PI, 2.0 * PI, "rad");
    pub const JOINT_VELOCITY: Range = Range::new(-1000.0, 1000.0, "rad/s");
    pub const TARGET: Range = Range::new(-PI, PI, "rad");
    pub const TRANSITION_TIME: Range = Range::new(1e-3, 1000.0, "s");
    pub const OMEGA: Range = Range::new(0.01, 100.0, "rad/s");
    pub const STEER: Range = Range::new(-0.9, 0.9, "");
    pub const FOOT_FORCE: Range = Range::new(0.0, 1e4, "N");
}

/// Parameters: fixed for a run, except the two switches, which may change at
/// any time. Defaults give the paper's robot a walk of period 1 s, duty factor
/// 0.75 and hip amplitude 0.2 rad.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// μ of eqs. (1)–(2), rad²: the hip amplitude is √μ.
    pub mu: f64,
    /// α of eqs. (1)–(2): speed of convergence to the limit cycle, 1/(rad²·s).
    pub alpha: f64,
    /// b of eq. (3): steepness of the stance/swing frequency switch, 1/rad.
    pub b: f64,
    /// K_ij of eqs. (4)–(5), the same for every pair, 1/s.
    pub coupling_gain: f64,
    /// T_c of eqs. (6)–(7), dimensionless (errata: not seconds).
    pub tc: f64,
    /// l1, thigh length, m.
    pub thigh_length_m: f64,
    /// l2, shank length, m.
    pub shank_length_m: f64,
    /// Knee flexion added at mid-swing, rad.
    pub knee_swing_rad: f64,
    /// Rhythmic bias compensation (section III-B): hip command −= pitch.
    pub bias_compensation: bool,
    /// Hip motion amplitude adjustment, eq. (8).
    pub amplitude_adjustment: bool,
    /// PD gain on the angle error, N·m/rad.
    pub kp: f64,
    /// PD gain on the velocity error, N·m·s/rad.
    pub kd: f64,
    /// Saturation of the PD torque, N·m.
    pub torque_limit_nm: f64,
    /// b of the torque outputs' friction compensation, N·m·s/rad: the PD
    /// torque gets b·q̇_cmd on top, for a plant whose joints have a viscous
    /// damping b (the PD then acts as if the damping were its own); 0 = none.
    pub friction_compensation_nm_s: f64,
    /// Largest internal integration step, s; caller steps are split into equal substeps.
    pub max_step_s: f64,
    /// Duration of the smooth blend of phase lags after a gait change, s (0 = at once).
    pub gait_transition_time_s: f64,
    /// Largest hip amplitude the amplitude adjustment may ask for, rad.
    pub amplitude_limit_rad: f64,
    /// Time constant τ of the low-pass filter of the pitch that the bias
    /// compensation subtracts (two cascaded first-order stages), s; 0 = the
    /// raw measured pitch, as the paper has it. See [`super::Controller::outputs`].
    pub pitch_filter_time_s: f64,
    /// Shape n of the knee's swing flexion kneeSwing·sⁿ, with s = −z/A rising
    /// from 0 at lift-off to 1 at mid-swing: 1 lifts and lands fast (a half
    /// sine), 2 lifts and lands with zero knee rate (sin²). Dimensionless.
    pub knee_swing_exponent: f64,
    /// Contact feedback into the CPG (Righetti & Ijspeert 2008, see
    /// [`super::feedback`]); off = the paper's CPG exactly.
    pub contact_feedback: bool,
    /// F_th: a foot force above it counts as loaded, N.
    pub load_threshold_n: f64,
    /// Longest hold of an oscillator at a switch, s.
    pub max_hold_time_s: f64,
    /// Rule 3's push of ż toward stance on early contact, rad/s.
    pub touchdown_rate_rad_s: f64,
    /// Stance-height compensation ([`super::stance::height_correction`]): the
    /// knee and hip keep each foot at its mid-stance height over the sweep;
    /// off = the paper's knee held at its medium value in stance.
    pub stance_height_compensation: bool,
    /// Swing-lift scaling ([`super::stance::swing_lift_gain`]): the swing's knee
    /// flexion scaled so that a bent leg lifts its foot as the initial posture
    /// does; off = the paper's fixed kneeSwing angle.
    pub swing_lift_scaling: bool,
    /// Constant-speed sweep ([`super::stance::constant_speed_sweep`]): every
    /// stance foot moves back at the same constant speed; off = the paper's
    /// hip sweep x.
    pub constant_speed_sweep: bool,
    /// Roll-levelling reflex ([`super::reflex`]): a
    /// vestibular leg-length reflex (not in the paper, which has no roll
    /// feedback; the walking study's first recommendation for a non-sticky
    /// contact): the stance legs on the low side lengthen, those on the high
    /// side shorten, by the measured [`Inputs::roll_rad`]; off = no roll feedback.
    pub levelling: bool,
    /// k of the levelling reflex: 1 levels the hips fully, dimensionless.
    pub levelling_gain: f64,
    /// k_pitch of the levelling reflex, on (pitch − posture pitch)·x: 0 = roll
    /// only (the default), 1 levels the hips fully in pitch, dimensionless.
    pub levelling_pitch_gain: f64,
    /// θ of the sway ([`super::reflex::sway_roll`]): the trunk's roll lean away
    /// from the swinging legs, through the levelling reflex; 0 = off (the
    /// default), rad.
    pub sway_roll_rad: f64,
    /// δ of the sway: how far its window leads the swing, in oscillator angle, rad.
    pub sway_lead_rad: f64,
    /// Largest leg-length change of the levelling reflex, either way, m.
    pub levelling_limit_m: f64,
    /// Time constant of the levelling weight w_i, which follows the commanded
    /// stance (1) and swing (0), s.
    pub levelling_blend_time_s: f64,
    /// Lateral distance of each hip from the trunk's mid-plane, m (y_i = +this
    /// for the left legs, −this for the right ones).
    pub hip_half_width_m: f64,
    /// Touch-down searching reflex ([`super::reflex`]): a stance
    /// foot that finds no ground in the first half of its stance reaches down
    /// (the study's touch-down search); off = none.
    pub touchdown_search: bool,
    /// Speed at which an unloaded early-stance foot reaches down, m/s.
    pub search_speed_m_s: f64,
    /// Largest reach of the search, m.
    pub search_depth_m: f64,
    /// A foot force at or above it ends the search (holds the reach), N.
    pub search_force_n: f64,
    /// Time constant of the release of the reach in swing, s.
    pub search_release_time_s: f64,
    /// The touch-down search over the whole stance, not only its first half: a
    /// foot that unloads late in its stance (a hind foot swept back to its
    /// posterior extreme, whose knee-held arc lifts it) reaches down too; off =
    /// the first half only (the study's touch-down search).
    pub search_whole_stance: bool,
    /// Time constant of the return of a held reach of the touch-down search, s
    /// (its ratchet: [`super::reflex`]); 0 = held as reached (the study's search).
    pub search_hold_time_s: f64,
    /// Posture-pitch compensation ([`super::reflex::posture_pitch`]): the bias
    /// compensation subtracts the pitch that the medium values imply on level
    /// ground instead of the measured pitch (the study's second
    /// recommendation); needs `bias_compensation`; off = the measured pitch.
    pub posture_pitch_compensation: bool,
    /// Longitudinal distance of each hip from the trunk's middle, m (the
    /// front and hind hips are 2·this apart).
    pub hip_half_length_m: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            mu: 0.0225,
            alpha: 100.0,
            b: 500.0,
            coupling_gain: 2.0,
            tc: 8.0,
            thigh_length_m: 0.35,
            shank_length_m: 0.38,
            knee_swing_rad: 0.35,
            bias_compensation: true,
            amplitude_adjustment: true,
            // Measured on the Exudyn model in torque mode (the PD held over each
            // 1 ms step): 5000/40 walked at 1.03× the kinematic speed, while
            // 3000/30, 3000/20, 2000/40 and 4000/30 drifted into walking backwards.
            kp: 5000.0,
            kd: 40.0,
            torque_limit_nm: 300.0,
            friction_compensation_nm_s: 0.0,
            max_step_s: 5e-4,
            gait_transition_time_s: 1.0,
            amplitude_limit_rad: FRAC_PI_3,
            pitch_filter_time_s: 0.25,
            knee_swing_exponent: 2.0,
            contact_feedback: false,
            // Body weight 470 N on three or four feet: 10 N is a light touch.
            load_threshold_n: 10.0,
            max_hold_time_s: 0.2,
            touchdown_rate_rad_s: 2.0,
            stance_height_compensation: false,
            swing_lift_scaling: false,
            constant_speed_sweep: false,
            levelling: false,
            levelling_gain: 1.0,
            levelling_pitch_gain: 0.0,
            sway_roll_rad: 0.0,
            sway_lead_rad: 0.0,
            levelling_limit_m: 0.03,
            levelling_blend_time_s: 0.03,
            hip_half_width_m: 0.30,
            touchdown_search: false,
            search_speed_m_s: 0.15,
            search_depth_m: 0.025,
            search_force_n: 20.0,
            search_whole_stance: false,
            search_release_time_s: 0.06,
            search_hold_time_s: 0.0,
            posture_pitch_compensation: false,
            hip_half_length_m: 0.45,
        }
    }
}

impl Params {
    /// Checks every value against its range ([`PARAMS`]), then the combinations.
    pub fn validate(&self) -> Result<(), ConfigError> {
        table::check(PARAMS, self)?;
        if self.mu.sqrt() > self.amplitude_limit_rad {
            return Err(ConfigError::Combination(format!(
                "the hip amplitude sqrt(mu) = {:.4} rad exceeds amplitudeLimit = {:.4} rad: \
                 lower mu or raise amplitudeLimit",
                self.mu.sqrt(),
                self.amplitude_limit_rad
            )));
        }
        Ok(())
    }

    /// The touch-down search's law ([`super::reflex::SearchLaw`]).
    #[must_use]
    pub fn search_law(&self) -> super::reflex::SearchLaw {
        super::reflex::SearchLaw {
            speed_m_s: self.search_speed_m_s,
            depth_m: self.search_depth_m,
            release_time_s: self.search_release_time_s,
            hold_time_s: self.search_hold_time_s,
        }
    }
}

/// Checks that the oscillator network is not too stiff for the internal
/// RK4 step (stable for |λ|·h up to about 2.8; a factor of about 3 is kept).
///
/// The stiffest rates are the radial Hopf rate 2αA², the coupling 3K, the
/// rotation ω and the frequency switch of eq. (3), b·|ω_stance − ω_swing|·A/4,
/// all at the largest amplitude allowed, A = amplitudeLimit.
pub fn check_stiffness(p: &Params, i: &Inputs) -> Result<(), ConfigError> {
    let a = p.amplitude_limit_rad;
    let (ws, wt) = (i.omega_swing_rad_s, i.omega_stance_rad_s);
    let stiffness = 2.0 * p.alpha * a * a
        + 3.0 * p.coupling_gain
        + ws.max(wt)
        + 0.25 * p.b * (wt - ws).abs() * a;
    if stiffness * p.max_step_s > 1.0 {
        return Err(ConfigError::Combination(format!(
            "the oscillator network is too stiff for the internal step: (2*alpha*amplitudeLimit^2 + \
             3*couplingGain + max(omegaSwing, omegaStance) + b*|omegaStance - omegaSwing|*amplitudeLimit/4) \
             * maxStep = {:.3} must be <= 1; lower alpha, couplingGain, b, amplitudeLimit, the frequencies \
             or maxStep",
            stiffness * p.max_step_s
        )));
    }
    Ok(())
}

/// Inputs: may change at every communication point.
#[derive(Clone, Debug, PartialEq)]
pub struct Inputs {
    /// Measured body pitch, nose up positive, rad.
    pub pitch_rad: f64,
    /// Measured joint angles, rad, in joint order (see [`super::joint_index`]).
    pub joint_angle_rad: [f64; JOINT_COUNT],
    /// Measured joint velocities, rad/s.
    pub joint_velocity_rad_s: [f64; JOINT_COUNT],
    /// O of eq. (6): target medium value per joint, rad.
    pub target_rad: [f64; JOINT_COUNT],
    /// T of eq. (6): transition time per joint, s.
    pub transition_time_s: [f64; JOINT_COUNT],
    /// ω_swing of eq. (3), rad/s.
    pub omega_swing_rad_s: f64,
    /// ω_stance of eq. (3), rad/s.
    pub omega_stance_rad_s: f64,
    /// The gait; a change starts a smooth transition. Overridden by a
    /// nonzero [`Inputs::gait_number`].
    pub gait: Gait,
    /// Steering: the left hip amplitudes are scaled by (1 − steer), the right
    /// ones by (1 + steer); positive turns left (yaw about +z). Dimensionless.
    pub steer: f64,
    /// The gait as a plain integer, for importers that ignore Enumeration
    /// variables (libcosim, ecos): 0 = follow [`Inputs::gait`]; 1..=4 = walk,
    /// trot, pace, bound, which then takes precedence over `gait`.
    pub gait_number: i64,
    /// Measured normal force on each foot, N, in leg order (0 = unloaded, or
    /// not connected); used by [`Params::contact_feedback`] and [`Params::touchdown_search`].
    pub foot_force_n: [f64; LEG_COUNT],
    /// Measured trunk roll about +x (x forward), left side up positive, rad;
    /// used only with [`Params::levelling`].
    pub roll_rad: f64,
}

/// The paper's initial posture (section IV): trunk–thigh π/3 and thigh–shank
/// 2π/3, that is hip = π/6 and knee = π/3 in this project's convention.
pub const INITIAL_HIP_RAD: f64 = FRAC_PI_6;
/// See [`INITIAL_HIP_RAD`].
pub const INITIAL_KNEE_RAD: f64 = FRAC_PI_3;

impl Default for Inputs {
    fn default() -> Self {
        let posture = [
            INITIAL_HIP_RAD,
            INITIAL_KNEE_RAD,
            INITIAL_HIP_RAD,
            INITIAL_KNEE_RAD,
            INITIAL_HIP_RAD,
            INITIAL_KNEE_RAD,
            INITIAL_HIP_RAD,
            INITIAL_KNEE_RAD,
        ];
        Self {
            pitch_rad: 0.0,
            joint_angle_rad: posture,
            joint_velocity_rad_s: [0.0; JOINT_COUNT],
            target_rad: posture,
            transition_time_s: [1.0; JOINT_COUNT],
            // Period π/ω_swing + π/ω_stance = 0.25 + 0.75 = 1 s, duty factor 0.75.
            omega_swing_rad_s: 4.0 * PI,
            omega_stance_rad_s: 4.0 * PI / 3.0,
            gait: Gait::Walk,
            steer: 0.0,
            gait_number: 0,
            foot_force_n: [0.0; LEG_COUNT],
            roll_rad: 0.0,
        }
    }
}

impl Inputs {
    /// The gait in effect: `gait_number` when it is nonzero (1..=4), else `gait`.
    #[must_use]
    pub fn effective_gait(&self) -> Gait {
        match self.gait_number {
            0 => self.gait,
            n => Gait::from_value(n).unwrap_or(self.gait),
        }
    }

    /// Checks every value against its range ([`INPUTS`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        table::check(INPUTS, self)?;
        Ok(())
    }
}

/// A Real field of one value.
macro_rules! real {
    ($field:ident, $range:expr) => {
        Value::Real {
            range: $range,
            get: |t, _| t.$field,
            set: |t, _, v| t.$field = v,
        }
    };
}

/// A Real field of one value per joint or leg.
macro_rules! real_each {
    ($field:ident, $range:expr) => {
        Value::Real {
            range: $range,
            get: |t, i| t.$field[i],
            set: |t, i, v| t.$field[i] = v,
        }
    };
}

/// A Boolean field.
macro_rules! switch {
    ($field:ident) => {
        Value::Bool {
            get: |t, _| t.$field,
            set: |t, _, v| t.$field = v,
        }
    };
}

/// A parameter that is fixed for a run.
const fn fixed(name: &'static str, description: &'static str, value: Value<Params>) -> Row<Params> {
    Row {
        name,
        scope: Scope::One,
        description,
        live: false,
        value,
    }
}

/// Every parameter, in the order of the encoded state and of the FMU's value
/// references (append only). Start values are those of `Params::default()`.
pub const PARAMS: &[Row<Params>] = &[
    fixed(
        "mu",
        "mu of eqs. (1)-(2): the hip oscillation amplitude is sqrt(mu)",
        real!(mu, ranges::MU),
    ),
    fixed(
        "alpha",
        "alpha of eqs. (1)-(2): rate of convergence to the limit cycle",
        real!(alpha, ranges::ALPHA),
    ),
    fixed(
        "b",
        "b of eq. (3): steepness of the stance/swing frequency switch",
        real!(b, ranges::B),
    ),
    fixed(
        "couplingGain",
        "K_ij of eqs. (4)-(5), the same for every pair of legs",
        real!(coupling_gain, ranges::COUPLING_GAIN),
    ),
    fixed(
        "Tc",
        "T_c of eqs. (6)-(7), dimensionless (8 in the paper)",
        real!(tc, ranges::TC),
    ),
    fixed(
        "thighLength",
        "l1, thigh length (hip to knee)",
        real!(thigh_length_m, ranges::SEGMENT_LENGTH),
    ),
    fixed(
        "shankLength",
        "l2, shank length (knee to foot)",
        real!(shank_length_m, ranges::SEGMENT_LENGTH),
    ),
    fixed(
        "kneeSwing",
        "knee flexion added at mid-swing (the knee holds its medium value in stance)",
        real!(knee_swing_rad, ranges::KNEE_SWING),
    ),
    Row {
        name: "biasCompensation",
        scope: Scope::One,
        description: "rhythmic bias compensation (section III-B) on/off: the pitch is subtracted from every hip command",
        live: true,
        value: switch!(bias_compensation),
    },
    Row {
        name: "amplitudeAdjustment",
        scope: Scope::One,
        description: "hip motion amplitude adjustment of eq. (8) on/off",
        live: true,
        value: switch!(amplitude_adjustment),
    },
    fixed(
        "kp",
        "PD servo gain on the angle error, for the torque outputs",
        real!(kp, ranges::KP),
    ),
    fixed(
        "kd",
        "PD servo gain on the velocity error, for the torque outputs",
        real!(kd, ranges::KD),
    ),
    fixed(
        "torqueLimit",
        "saturation of the PD torque outputs",
        real!(torque_limit_nm, ranges::TORQUE_LIMIT),
    ),
    fixed(
        "maxStep",
        "largest internal integration step; a communication step is split into equal substeps",
        real!(max_step_s, ranges::MAX_STEP),
    ),
    fixed(
        "gaitTransitionTime",
        "duration of the smooth blend of phase lags after a gait change (0 = at once)",
        real!(gait_transition_time_s, ranges::GAIT_TRANSITION_TIME),
    ),
    fixed(
        "amplitudeLimit",
        "largest hip amplitude that eq. (8) and steering may ask for",
        real!(amplitude_limit_rad, ranges::AMPLITUDE_LIMIT),
    ),
    fixed(
        "pitchFilterTime",
        "time constant of the two-stage low-pass filter of the pitch that the bias compensation subtracts (0 = the raw pitch, as in the paper)",
        real!(pitch_filter_time_s, ranges::PITCH_FILTER_TIME),
    ),
    fixed(
        "kneeSwingExponent",
        "shape n of the swing flexion kneeSwing*s^n, s = -z/amplitude: 1 lifts and lands fast (half sine), 2 with zero knee rate (sin^2)",
        real!(knee_swing_exponent, ranges::KNEE_SWING_EXPONENT),
    ),
    Row {
        name: "contactFeedback",
        scope: Scope::One,
        description: "contact feedback into the CPG (Righetti & Ijspeert 2008) on/off: hold a leg's oscillator at lift-off while its foot is loaded and at touch-down until it is, push it to stance on early contact; off = the paper's CPG exactly",
        live: true,
        value: switch!(contact_feedback),
    },
    fixed(
        "loadThreshold",
        "contact feedback: a foot force above it counts as loaded",
        real!(load_threshold_n, ranges::LOAD_THRESHOLD),
    ),
    fixed(
        "maxHoldTime",
        "contact feedback: longest hold of an oscillator at a switch, after which it is released (0 = no holds)",
        real!(max_hold_time_s, ranges::MAX_HOLD_TIME),
    ),
    fixed(
        "touchdownRate",
        "contact feedback: added to dz/dt of a loaded leg in the second half of swing (x > 0), toward stance",
        real!(touchdown_rate_rad_s, ranges::TOUCHDOWN_RATE),
    ),
    Row {
        name: "stanceHeightCompensation",
        scope: Scope::One,
        description: "stance-height compensation on/off: the knee and hip keep each foot at its mid-stance height over the hip sweep, by the leg's inverse kinematics (section III-B's AEP/PEP height difference); off = the paper's knee held in stance",
        live: true,
        value: switch!(stance_height_compensation),
    },
    Row {
        name: "constantSpeedSweep",
        scope: Scope::One,
        description: "constant-speed sweep on/off: every stance foot moves back at the same constant speed (tan of the hip sweep linear in the oscillator's phase) and the swing is a cubic landing at that rate; off = the paper's hip sweep x",
        live: true,
        value: switch!(constant_speed_sweep),
    },
    Row {
        name: "levelling",
        scope: Scope::One,
        description: "roll-levelling reflex on/off (a vestibular leg-length reflex, not in the paper): each stance foot is lowered by w*clip(-levellingGain*roll*y - levellingPitchGain*(pitch - posture pitch)*x, +-levellingLimit) (y = +-hipHalfWidth, left +; x = +-hipHalfLength, front +), so the low side's legs lengthen; w follows the commanded stance over levellingBlendTime; off = no roll feedback",
        live: true,
        value: switch!(levelling),
    },
    fixed(
        "levellingGain",
        "levelling reflex: gain k on roll*y (1 = the hips level fully)",
        real!(levelling_gain, ranges::LEVELLING_GAIN),
    ),
    fixed(
        "levellingLimit",
        "levelling reflex: largest change of a foot's height, either way",
        real!(levelling_limit_m, ranges::LEVELLING_LIMIT),
    ),
    fixed(
        "levellingBlendTime",
        "levelling reflex: time constant of the weight w that follows the commanded stance (1) and swing (0), so that a swing foot is never pushed down",
        real!(levelling_blend_time_s, ranges::BLEND_TIME),
    ),
    fixed(
        "hipHalfWidth",
        "lateral distance of each hip from the trunk's mid-plane (y = + for the left legs, - for the right), for the levelling reflex",
        real!(hip_half_width_m, ranges::HIP_HALF_WIDTH),
    ),
    Row {
        name: "touchdownSearch",
        scope: Scope::One,
        description: "touch-down searching reflex on/off: while a leg is in commanded stance, in its first half (x > 0) and its footForce < searchForce, its foot reaches down at searchSpeed up to searchDepth; held while loaded or in the second half; released in swing over searchReleaseTime. With no force connected (0) every stance searches to searchDepth. Off = none",
        live: true,
        value: switch!(touchdown_search),
    },
    fixed(
        "searchSpeed",
        "touch-down search: speed at which an unloaded early-stance foot reaches down",
        real!(search_speed_m_s, ranges::SEARCH_SPEED),
    ),
    fixed(
        "searchDepth",
        "touch-down search: largest reach below the commanded foot height",
        real!(search_depth_m, ranges::SEARCH_DEPTH),
    ),
    fixed(
        "searchForce",
        "touch-down search: a footForce at or above it counts as ground found (the reach is held)",
        real!(search_force_n, ranges::SEARCH_FORCE),
    ),
    fixed(
        "searchReleaseTime",
        "touch-down search: time constant of the release of the reach in swing",
        real!(search_release_time_s, ranges::BLEND_TIME),
    ),
    Row {
        name: "posturePitchCompensation",
        scope: Scope::One,
        description: "posture-pitch compensation on/off (with biasCompensation on): the bias compensation subtracts the pitch the medium values imply on level ground, atan2(zH - zF, 2*hipHalfLength) with zF, zH the mean foot heights below the front and hind hips, instead of the measured pitch; off = the measured (filtered) pitch",
        live: true,
        value: switch!(posture_pitch_compensation),
    },
    fixed(
        "hipHalfLength",
        "longitudinal distance of each hip from the trunk's middle (front and hind hips 2*hipHalfLength apart), for the posture-pitch compensation",
        real!(hip_half_length_m, ranges::HIP_HALF_LENGTH),
    ),
    Row {
        name: "swingLiftScaling",
        scope: Scope::One,
        description: "swing-lift scaling on/off: the knee's swing flexion is scaled by (sin k0/L0)/(sin k/L) of the initial and the current knee medium value, so that a crouched leg lifts its foot as high as the initial posture does (the swing's counterpart of eq. (8)); off = the paper's fixed kneeSwing angle",
        live: true,
        value: switch!(swing_lift_scaling),
    },
    // Appended after the earlier parameters so that their value references stay.
    fixed(
        "frictionCompensation",
        "friction compensation of the PD torque outputs: torque = clamp(kp*(cmd - q) + kd*(rate - qd) + frictionCompensation*rate, +-torqueLimit), for a robot whose joints have this viscous damping; 0 = the plain PD (the default)",
        real!(friction_compensation_nm_s, ranges::KD),
    ),
    fixed(
        "levellingPitchGain",
        "levelling reflex: gain on (pitch - posture pitch)*x (x = +-hipHalfLength, front +): the high end's legs shorten; 0 = roll only (the default)",
        real!(levelling_pitch_gain, ranges::LEVELLING_GAIN),
    ),
    fixed(
        "swayRoll",
        "sway (with levelling on): the levelling reflex rolls the trunk to swayRoll*clip(sum of +-(1 - z/r)/2, +-1) over the legs (+ left, - right), a lean away from the swinging legs that starts in the late stance and moves the COG toward the support triangle (a sagittal leg tilts with the trunk: about 0.6 m * swayRoll sideways); cancels in a trot; 0 = off (the default)",
        real!(sway_roll_rad, ranges::SWAY_ROLL),
    ),
    fixed(
        "swayLead",
        "sway: how far its window leads the swing, as an oscillator angle delta: g = (1 - sin(phi + delta))/2 with (x, z) = r (cos phi, sin phi); 0 = the lean largest at mid-swing, pi/2 = at the lift-off and none at the touch-down",
        real!(sway_lead_rad, ranges::SWAY_LEAD),
    ),
    Row {
        name: "searchWholeStance",
        scope: Scope::One,
        description: "touch-down search over the whole stance on/off: a stance foot below searchForce reaches down in the second half of the stance too (x <= 0), where the knee-held arc lifts a foot swept back to its posterior extreme; off = the first half only",
        live: true,
        value: switch!(search_whole_stance),
    },
    fixed(
        "searchHoldTime",
        "touch-down search: time constant of the return of a held reach (loaded, or in the second half of the stance), so that the stance legs' common reach, which lifts the trunk and which each landing foot would reach again, returns; 0 = held as reached (the default)",
        real!(search_hold_time_s, ranges::SEARCH_HOLD_TIME),
    ),
];

/// An input of one value per joint or leg, or one.
const fn input(
    name: &'static str,
    scope: Scope,
    description: &'static str,
    value: Value<Inputs>,
) -> Row<Inputs> {
    Row {
        name,
        scope,
        description,
        live: true,
        value,
    }
}

/// Every input, in the order of the encoded state and of the FMU's value
/// references (append only). Start values are those of `Inputs::default()`.
pub const INPUTS: &[Row<Inputs>] = &[
    input(
        "pitch",
        Scope::One,
        "measured body pitch, nose up positive",
        real!(pitch_rad, ranges::PITCH),
    ),
    input(
        "angle",
        Scope::PerJoint,
        "measured {} angle",
        real_each!(joint_angle_rad, ranges::JOINT_ANGLE),
    ),
    input(
        "velocity",
        Scope::PerJoint,
        "measured {} angular velocity",
        real_each!(joint_velocity_rad_s, ranges::JOINT_VELOCITY),
    ),
    input(
        "target",
        Scope::PerJoint,
        "O of eq. (6): target medium value of {}; its start value is the paper's initial posture and the initial medium value",
        real_each!(target_rad, ranges::TARGET),
    ),
    input(
        "transitionTime",
        Scope::PerJoint,
        "T of eq. (6): transition time of the medium value of {}",
        real_each!(transition_time_s, ranges::TRANSITION_TIME),
    ),
    input(
        "omegaSwing",
        Scope::One,
        "omega_swing of eq. (3): oscillator frequency in swing (z < 0)",
        real!(omega_swing_rad_s, ranges::OMEGA),
    ),
    input(
        "omegaStance",
        Scope::One,
        "omega_stance of eq. (3): oscillator frequency in stance (z > 0)",
        real!(omega_stance_rad_s, ranges::OMEGA),
    ),
    input(
        "gait",
        Scope::One,
        "the gait; a change starts a smooth transition of the phase lags; the pace and the bound are not held by the co-simulated robot (the Gait type's items; a warning is logged when one is chosen)",
        Value::Gait {
            get: |t| t.gait,
            set: |t, g| t.gait = g,
        },
    ),
    input(
        "steer",
        Scope::One,
        "steering: left hip amplitudes x (1 - steer), right x (1 + steer); positive turns left",
        real!(steer, ranges::STEER),
    ),
    input(
        "gaitNumber",
        Scope::One,
        "the gait as an Integer, for importers that ignore Enumeration variables (libcosim, ecos): 0 = follow `gait`; 1 walk, 2 trot, 3 pace, 4 bound, which then overrides `gait`",
        Value::Int {
            min: 0,
            max: 4,
            get: |t, _| t.gait_number,
            set: |t, _, v| t.gait_number = v,
        },
    ),
    input(
        "footForce",
        Scope::PerLeg,
        "measured normal ground force on the foot of {} (0 = unloaded or not connected); used by contactFeedback and touchdownSearch",
        real_each!(foot_force_n, ranges::FOOT_FORCE),
    ),
    input(
        "roll",
        Scope::One,
        "measured trunk roll about +x (x forward), left side up positive; used only with levelling on",
        real!(roll_rad, ranges::ROLL),
    ),
];
