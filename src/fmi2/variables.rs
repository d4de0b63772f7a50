//! The FMU's variables: the one table from which `modelDescription.xml` is
//! generated ([`super::model_description`]) and through which every
//! `fmi2Get*`/`fmi2Set*` call reaches the controller.
//!
//! Each [`Variable`] carries its contract name (`../shared/DESIGN.md`, "The
//! FMU contract"), value reference, causality, variability, unit, valid range
//! (the constants of [`crate::controller::ranges`]), description and an
//! accessor ([`RealSlot`], [`BoolSlot`], [`Kind::Gait`]) that reads or writes
//! the field of [`Params`], [`Inputs`] or [`Outputs`] it stands for. Start
//! values are read through the same accessors from `Params::default()` and
//! `Inputs::default()`, so they cannot drift from the controller's defaults.
//!
//! Value references are unique across all types and grouped in blocks:
//! parameters from 1, inputs from 100, outputs from 1000. They are part of the
//! FMU's interface: append new variables at the end of a block, never renumber.

use std::sync::LazyLock;

use crate::controller::{
    Inputs, JOINT_COUNT, LEG_COUNT, Leg, Outputs, Params, Range, joint_name, ranges,
};

/// FMI 2.0 `causality` (spec 2.2.7, the values this FMU uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::Input => "input",
            Self::Output => "output",
        }
    }
}

/// FMI 2.0 `variability` (spec 2.2.7, the values this FMU uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Parameter settable only before `fmi2ExitInitializationMode`.
    Fixed,
    /// Parameter settable also between steps.
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

macro_rules! field_enum {
    ($(#[$m:meta])* $name:ident on $target:ty : $ty:ty { $($variant:ident => $field:ident),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name { $($variant),* }
        impl $name {
            #[must_use]
            #[inline]
            pub fn get(self, t: &$target) -> $ty {
                match self { $(Self::$variant => t.$field),* }
            }
            #[inline]
            pub fn set(self, t: &mut $target, v: $ty) {
                match self { $(Self::$variant => t.$field = v),* }
            }
        }
    };
}

field_enum! {
    /// A Real parameter: a field of [`Params`].
    ParamReal on Params: f64 {
        Mu => mu, Alpha => alpha, B => b, CouplingGain => coupling_gain, Tc => tc,
        ThighLength => thigh_length_m, ShankLength => shank_length_m, KneeSwing => knee_swing_rad,
        Kp => kp, Kd => kd, TorqueLimit => torque_limit_nm, MaxStep => max_step_s,
        GaitTransitionTime => gait_transition_time_s, AmplitudeLimit => amplitude_limit_rad,
        PitchFilterTime => pitch_filter_time_s, KneeSwingExponent => knee_swing_exponent,
    }
}

field_enum! {
    /// A Boolean parameter: a field of [`Params`].
    ParamBool on Params: bool {
        BiasCompensation => bias_compensation, AmplitudeAdjustment => amplitude_adjustment,
    }
}

/// A Real input: a field (or an element of an 8-joint field) of [`Inputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputReal {
    Pitch,
    Angle(usize),
    Velocity(usize),
    Target(usize),
    TransitionTime(usize),
    OmegaSwing,
    OmegaStance,
    Steer,
}

impl InputReal {
    #[must_use]
    #[inline]
    pub fn get(self, i: &Inputs) -> f64 {
        match self {
            Self::Pitch => i.pitch_rad,
            Self::Angle(j) => i.joint_angle_rad[j],
            Self::Velocity(j) => i.joint_velocity_rad_s[j],
            Self::Target(j) => i.target_rad[j],
            Self::TransitionTime(j) => i.transition_time_s[j],
            Self::OmegaSwing => i.omega_swing_rad_s,
            Self::OmegaStance => i.omega_stance_rad_s,
            Self::Steer => i.steer,
        }
    }

    #[inline]
    pub fn set(self, i: &mut Inputs, v: f64) {
        match self {
            Self::Pitch => i.pitch_rad = v,
            Self::Angle(j) => i.joint_angle_rad[j] = v,
            Self::Velocity(j) => i.joint_velocity_rad_s[j] = v,
            Self::Target(j) => i.target_rad[j] = v,
            Self::TransitionTime(j) => i.transition_time_s[j] = v,
            Self::OmegaSwing => i.omega_swing_rad_s = v,
            Self::OmegaStance => i.omega_stance_rad_s = v,
            Self::Steer => i.steer = v,
        }
    }
}

/// A Real output: an element of a per-joint or per-leg field of [`Outputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputReal {
    Command(usize),
    CommandRate(usize),
    Torque(usize),
    Medium(usize),
    X(usize),
    Z(usize),
    Amplitude(usize),
    LegLength(usize),
    CompensationPitch,
}

impl OutputReal {
    #[must_use]
    #[inline]
    pub fn get(self, o: &Outputs) -> f64 {
        match self {
            Self::Command(j) => o.command_rad[j],
            Self::CommandRate(j) => o.command_rate_rad_s[j],
            Self::Torque(j) => o.torque_nm[j],
            Self::Medium(j) => o.medium_rad[j],
            Self::X(l) => o.x[l],
            Self::Z(l) => o.z[l],
            Self::Amplitude(l) => o.amplitude_rad[l],
            Self::LegLength(l) => o.leg_length_m[l],
            Self::CompensationPitch => o.compensation_pitch_rad,
        }
    }
}

/// A Boolean output: an element of a per-leg field of [`Outputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputBool {
    Stance(usize),
    AmplitudeClamped(usize),
}

impl OutputBool {
    #[must_use]
    #[inline]
    pub fn get(self, o: &Outputs) -> bool {
        match self {
            Self::Stance(l) => o.stance[l],
            Self::AmplitudeClamped(l) => o.amplitude_clamped[l],
        }
    }
}

/// Where a Real variable lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RealSlot {
    Param(ParamReal),
    Input(InputReal),
    Output(OutputReal),
}

/// Where a Boolean variable lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoolSlot {
    Param(ParamBool),
    Output(OutputBool),
}

/// The FMI type of a variable, with what the type needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// `<Real>`: accessed by `fmi2GetReal`/`fmi2SetReal`. `unit` is one of the
    /// units of [`super::model_description`] ("" = dimensionless); `range` is
    /// the valid interval of a parameter or input (`min`/`max` in the XML).
    Real {
        slot: RealSlot,
        unit: &'static str,
        range: Option<Range>,
    },
    /// `<Boolean>`: `fmi2GetBoolean`/`fmi2SetBoolean`.
    Boolean(BoolSlot),
    /// `<Enumeration declaredType="Gait">`: the input `gait`, by
    /// `fmi2GetInteger`/`fmi2SetInteger`, values [`Gait`] 1..=4.
    Gait,
}

/// One FMU variable.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind,
    pub description: String,
}

/// A start value, read from the controller's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    Real(f64),
    Boolean(bool),
    Integer(i64),
}

impl Variable {
    /// FMI 2.0 type name of the XML element (`Real`, `Boolean`, `Enumeration`).
    #[must_use]
    pub const fn type_name(&self) -> &'static str {
        match self.kind {
            Kind::Real { .. } => "Real",
            Kind::Boolean(_) => "Boolean",
            Kind::Gait => "Enumeration",
        }
    }

    /// The start value of a parameter or input: `Params::default()` /
    /// `Inputs::default()` read through the accessor. Outputs have none
    /// (`initial="calculated"`).
    #[must_use]
    pub fn start(&self) -> Option<Start> {
        let (p, i) = (Params::default(), Inputs::default());
        match self.kind {
            Kind::Real {
                slot: RealSlot::Param(f),
                ..
            } => Some(Start::Real(f.get(&p))),
            Kind::Real {
                slot: RealSlot::Input(f),
                ..
            } => Some(Start::Real(f.get(&i))),
            Kind::Boolean(BoolSlot::Param(f)) => Some(Start::Boolean(f.get(&p))),
            Kind::Gait => Some(Start::Integer(i.gait as i64)),
            Kind::Real {
                slot: RealSlot::Output(_),
                ..
            }
            | Kind::Boolean(BoolSlot::Output(_)) => None,
        }
    }
}

/// First value reference of the parameters.
pub const VR_PARAMETERS: u32 = 1;
/// First value reference of the inputs.
pub const VR_INPUTS: u32 = 100;
/// First value reference of the outputs.
pub const VR_OUTPUTS: u32 = 1000;

struct Builder {
    vars: Vec<Variable>,
    next_vr: u32,
}

impl Builder {
    fn block(&mut self, first_vr: u32) {
        assert!(self.next_vr <= first_vr, "value reference blocks overlap");
        self.next_vr = first_vr;
    }

    fn push(
        &mut self,
        name: impl Into<String>,
        causality: Causality,
        variability: Variability,
        kind: Kind,
        description: impl Into<String>,
    ) {
        self.vars.push(Variable {
            name: name.into(),
            value_reference: self.next_vr,
            causality,
            variability,
            kind,
            description: description.into(),
        });
        self.next_vr += 1;
    }

    fn param(&mut self, name: &str, f: ParamReal, range: Range, description: &str) {
        let kind = Kind::Real {
            slot: RealSlot::Param(f),
            unit: range.unit,
            range: Some(range),
        };
        self.push(
            name,
            Causality::Parameter,
            Variability::Fixed,
            kind,
            description,
        );
    }

    /// A tunable Boolean parameter.
    fn switch(&mut self, name: &str, f: ParamBool, description: &str) {
        self.push(
            name,
            Causality::Parameter,
            Variability::Tunable,
            Kind::Boolean(BoolSlot::Param(f)),
            description,
        );
    }

    fn input(
        &mut self,
        name: impl Into<String>,
        f: InputReal,
        range: Range,
        description: impl Into<String>,
    ) {
        let kind = Kind::Real {
            slot: RealSlot::Input(f),
            unit: range.unit,
            range: Some(range),
        };
        self.push(
            name,
            Causality::Input,
            Variability::Continuous,
            kind,
            description,
        );
    }

    fn output(
        &mut self,
        name: impl Into<String>,
        f: OutputReal,
        unit: &'static str,
        description: impl Into<String>,
    ) {
        let kind = Kind::Real {
            slot: RealSlot::Output(f),
            unit,
            range: None,
        };
        self.push(
            name,
            Causality::Output,
            Variability::Continuous,
            kind,
            description,
        );
    }

    fn output_bool(
        &mut self,
        name: impl Into<String>,
        f: OutputBool,
        description: impl Into<String>,
    ) {
        self.push(
            name,
            Causality::Output,
            Variability::Discrete,
            Kind::Boolean(BoolSlot::Output(f)),
            description,
        );
    }
}

fn leg_name(l: usize) -> &'static str {
    Leg::ALL[l].name()
}

fn build() -> Vec<Variable> {
    use InputReal as I;
    use OutputReal as O;
    use ParamReal as P;
    let mut b = Builder {
        vars: Vec::new(),
        next_vr: 0,
    };

    b.block(VR_PARAMETERS);
    b.param(
        "mu",
        P::Mu,
        ranges::MU,
        "mu of eqs. (1)-(2): the hip oscillation amplitude is sqrt(mu)",
    );
    b.param(
        "alpha",
        P::Alpha,
        ranges::ALPHA,
        "alpha of eqs. (1)-(2): rate of convergence to the limit cycle",
    );
    b.param(
        "b",
        P::B,
        ranges::B,
        "b of eq. (3): steepness of the stance/swing frequency switch",
    );
    b.param(
        "couplingGain",
        P::CouplingGain,
        ranges::COUPLING_GAIN,
        "K_ij of eqs. (4)-(5), the same for every pair of legs",
    );
    b.param(
        "Tc",
        P::Tc,
        ranges::TC,
        "T_c of eqs. (6)-(7), dimensionless (8 in the paper)",
    );
    b.param(
        "thighLength",
        P::ThighLength,
        ranges::SEGMENT_LENGTH,
        "l1, thigh length (hip to knee)",
    );
    b.param(
        "shankLength",
        P::ShankLength,
        ranges::SEGMENT_LENGTH,
        "l2, shank length (knee to foot)",
    );
    b.param(
        "kneeSwing",
        P::KneeSwing,
        ranges::KNEE_SWING,
        "knee flexion added at mid-swing (the knee holds its medium value in stance)",
    );
    b.switch("biasCompensation", ParamBool::BiasCompensation, "rhythmic bias compensation (section III-B) on/off: the pitch is subtracted from every hip command");
    b.switch(
        "amplitudeAdjustment",
        ParamBool::AmplitudeAdjustment,
        "hip motion amplitude adjustment of eq. (8) on/off",
    );
    b.param(
        "kp",
        P::Kp,
        ranges::KP,
        "PD servo gain on the angle error, for the torque outputs",
    );
    b.param(
        "kd",
        P::Kd,
        ranges::KD,
        "PD servo gain on the velocity error, for the torque outputs",
    );
    b.param(
        "torqueLimit",
        P::TorqueLimit,
        ranges::TORQUE_LIMIT,
        "saturation of the PD torque outputs",
    );
    b.param(
        "maxStep",
        P::MaxStep,
        ranges::MAX_STEP,
        "largest internal integration step; a communication step is split into equal substeps",
    );
    b.param(
        "gaitTransitionTime",
        P::GaitTransitionTime,
        ranges::GAIT_TRANSITION_TIME,
        "duration of the smooth blend of phase lags after a gait change (0 = at once)",
    );
    b.param(
        "amplitudeLimit",
        P::AmplitudeLimit,
        ranges::AMPLITUDE_LIMIT,
        "largest hip amplitude that eq. (8) and steering may ask for",
    );
    b.param("pitchFilterTime", P::PitchFilterTime, ranges::PITCH_FILTER_TIME, "time constant of the two-stage low-pass filter of the pitch that the bias compensation subtracts (0 = the raw pitch, as in the paper)");
    b.param("kneeSwingExponent", P::KneeSwingExponent, ranges::KNEE_SWING_EXPONENT, "shape n of the swing flexion kneeSwing*s^n, s = -z/amplitude: 1 lifts and lands fast (half sine), 2 with zero knee rate (sin^2)");

    b.block(VR_INPUTS);
    b.input(
        "pitch",
        I::Pitch,
        ranges::PITCH,
        "measured body pitch, nose up positive",
    );
    for j in 0..JOINT_COUNT {
        b.input(
            format!("{}.angle", joint_name(j)),
            I::Angle(j),
            ranges::JOINT_ANGLE,
            format!("measured {} angle", joint_name(j)),
        );
    }
    for j in 0..JOINT_COUNT {
        b.input(
            format!("{}.velocity", joint_name(j)),
            I::Velocity(j),
            ranges::JOINT_VELOCITY,
            format!("measured {} angular velocity", joint_name(j)),
        );
    }
    for j in 0..JOINT_COUNT {
        b.input(
            format!("{}.target", joint_name(j)),
            I::Target(j),
            ranges::TARGET,
            format!("O of eq. (6): target medium value of {}; its start value is the paper's initial posture and the initial medium value", joint_name(j)),
        );
    }
    for j in 0..JOINT_COUNT {
        b.input(
            format!("{}.transitionTime", joint_name(j)),
            I::TransitionTime(j),
            ranges::TRANSITION_TIME,
            format!(
                "T of eq. (6): transition time of the medium value of {}",
                joint_name(j)
            ),
        );
    }
    b.input(
        "omegaSwing",
        I::OmegaSwing,
        ranges::OMEGA,
        "omega_swing of eq. (3): oscillator frequency in swing (z < 0)",
    );
    b.input(
        "omegaStance",
        I::OmegaStance,
        ranges::OMEGA,
        "omega_stance of eq. (3): oscillator frequency in stance (z > 0)",
    );
    b.push(
        "gait",
        Causality::Input,
        Variability::Discrete,
        Kind::Gait,
        "the gait; a change starts a smooth transition of the phase lags",
    );
    b.input(
        "steer",
        I::Steer,
        ranges::STEER,
        "steering: left hip amplitudes x (1 - steer), right x (1 + steer); positive turns left",
    );

    b.block(VR_OUTPUTS);
    let angle = ranges::TARGET.unit;
    let rate = ranges::JOINT_VELOCITY.unit;
    let torque = ranges::TORQUE_LIMIT.unit;
    let length = ranges::SEGMENT_LENGTH.unit;
    for j in 0..JOINT_COUNT {
        b.output(
            format!("{}.command", joint_name(j)),
            O::Command(j),
            angle,
            format!("{} angle command", joint_name(j)),
        );
    }
    for j in 0..JOINT_COUNT {
        b.output(
            format!("{}.commandRate", joint_name(j)),
            O::CommandRate(j),
            rate,
            format!(
                "time derivative of the {} command (pitch held constant)",
                joint_name(j)
            ),
        );
    }
    for j in 0..JOINT_COUNT {
        b.output(
            format!("{}.torque", joint_name(j)),
            O::Torque(j),
            torque,
            format!("PD torque of {} toward its command from the measured angle and velocity, saturated at torqueLimit", joint_name(j)),
        );
    }
    for j in 0..JOINT_COUNT {
        b.output(
            format!("{}.medium", joint_name(j)),
            O::Medium(j),
            angle,
            format!("y of eq. (6): medium value of {}", joint_name(j)),
        );
    }
    for l in 0..LEG_COUNT {
        b.output(
            format!("{}.x", leg_name(l)),
            O::X(l),
            angle,
            format!("oscillator state x of {} (drives the hip)", leg_name(l)),
        );
    }
    for l in 0..LEG_COUNT {
        b.output(
            format!("{}.z", leg_name(l)),
            O::Z(l),
            angle,
            format!("oscillator state z of {} (> 0 in stance)", leg_name(l)),
        );
    }
    for l in 0..LEG_COUNT {
        b.output(
            format!("{}.amplitude", leg_name(l)),
            O::Amplitude(l),
            angle,
            format!(
                "hip oscillation amplitude in effect for {} (eq. 8, steering, limit)",
                leg_name(l)
            ),
        );
    }
    for l in 0..LEG_COUNT {
        b.output(
            format!("{}.legLength", leg_name(l)),
            O::LegLength(l),
            length,
            format!(
                "L_cur of {}: hip-to-foot length from the knee medium value",
                leg_name(l)
            ),
        );
    }
    for l in 0..LEG_COUNT {
        b.output_bool(
            format!("{}.stance", leg_name(l)),
            OutputBool::Stance(l),
            format!("{} is in stance (z > 0)", leg_name(l)),
        );
    }
    for l in 0..LEG_COUNT {
        b.output_bool(
            format!("{}.amplitudeClamped", leg_name(l)),
            OutputBool::AmplitudeClamped(l),
            format!("the hip amplitude of {} is limited at amplitudeLimit (eq. 8 or steering asked for more)", leg_name(l)),
        );
    }
    b.output(
        "compensationPitch",
        O::CompensationPitch,
        angle,
        "the pitch the bias compensation subtracts from every hip command (the pitch filtered over pitchFilterTime; 0 with biasCompensation off)",
    );
    b.vars
}

/// Every variable, in `<ModelVariables>` order (ascending value reference).
pub static VARIABLES: LazyLock<Vec<Variable>> = LazyLock::new(build);

/// The variable of value reference `vr`, if any.
#[must_use]
pub fn find(vr: u32) -> Option<&'static Variable> {
    let vars = &*VARIABLES;
    vars.binary_search_by_key(&vr, |v| v.value_reference)
        .ok()
        .map(|i| &vars[i])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn names_and_value_references_are_unique_and_sorted() {
        let names: HashSet<_> = VARIABLES.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names.len(), VARIABLES.len());
        assert!(
            VARIABLES
                .windows(2)
                .all(|w| w[0].value_reference < w[1].value_reference)
        );
        for v in VARIABLES.iter() {
            assert_eq!(find(v.value_reference).map(|f| &f.name), Some(&v.name));
        }
        assert!(find(0).is_none() && find(99).is_none() && find(999_999).is_none());
    }

    #[test]
    fn start_values_are_in_range() {
        for v in VARIABLES.iter() {
            if let (Kind::Real { range: Some(r), .. }, Some(Start::Real(s))) = (v.kind, v.start()) {
                assert!(
                    r.contains(s),
                    "{}: start {s} outside [{}, {}]",
                    v.name,
                    r.min,
                    r.max
                );
            }
        }
    }
}
