//! The FMU's variables: the one table from which `modelDescription.xml` is
//! generated ([`super::model_description`]) and through which every
//! `fmi2Get*`/`fmi2Set*` call reaches the controller.
//!
//! Parameters and inputs are not declared here: each is a row of the
//! controller's tables ([`PARAMS`], [`INPUTS`]), which carry the contract name
//! (`../shared/DESIGN.md`, "The FMU contract"), unit, range, description and
//! accessors; this module expands the rows into variables (a per-joint row
//! into 8) and gives them value references, causality and variability.
//! Outputs are declared here. Start values are read through the accessors
//! from `Params::default()` and `Inputs::default()`, so they cannot drift
//! from the controller's defaults.
//!
//! Value references are unique across all types and grouped in blocks:
//! parameters from 1, inputs from 100, outputs from 1000. They are part of the
//! FMU's interface: append new variables at the end of a block, never renumber.

use std::sync::LazyLock;

use crate::controller::table::{Element, Value};
use crate::controller::{
    INPUTS, Inputs, JOINT_COUNT, LEG_COUNT, Leg, Outputs, PARAMS, Params, Range, joint_name, ranges,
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
    LevellingOffset(usize),
    SearchDepth(usize),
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
            Self::LevellingOffset(l) => o.levelling_offset_m[l],
            Self::SearchDepth(l) => o.search_depth_m[l],
        }
    }
}

/// A Boolean output: an element of a per-leg field of [`Outputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputBool {
    Stance(usize),
    AmplitudeClamped(usize),
    Held(usize),
}

impl OutputBool {
    #[must_use]
    #[inline]
    pub fn get(self, o: &Outputs) -> bool {
        match self {
            Self::Stance(l) => o.stance[l],
            Self::AmplitudeClamped(l) => o.amplitude_clamped[l],
            Self::Held(l) => o.held[l],
        }
    }
}

/// Where a Real variable lives: an element of a row of the controller's
/// tables, or an output.
#[derive(Clone, Copy, Debug)]
pub enum RealSlot {
    Param(Element<Params>),
    Input(Element<Inputs>),
    Output(OutputReal),
}

/// Where a Boolean variable lives.
#[derive(Clone, Copy, Debug)]
pub enum BoolSlot {
    Param(Element<Params>),
    Output(OutputBool),
}

/// The FMI type of a variable, with what the type needs.
#[derive(Clone, Copy, Debug)]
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
    /// `<Integer>` input with `min`/`max`: `fmi2GetInteger`/`fmi2SetInteger`.
    Integer {
        slot: Element<Inputs>,
        min: i64,
        max: i64,
    },
    /// `<Enumeration declaredType="Gait">`: the input `gait`, by
    /// `fmi2GetInteger`/`fmi2SetInteger`, values [`crate::Gait`] 1..=4.
    Gait(Element<Inputs>),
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
            Kind::Integer { .. } => "Integer",
            Kind::Gait(_) => "Enumeration",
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
            } => Some(Start::Real(f.real(&p))),
            Kind::Real {
                slot: RealSlot::Input(f),
                ..
            } => Some(Start::Real(f.real(&i))),
            Kind::Boolean(BoolSlot::Param(f)) => Some(Start::Boolean(f.boolean(&p))),
            Kind::Integer { slot, .. } | Kind::Gait(slot) => Some(Start::Integer(slot.integer(&i))),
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
    use OutputReal as O;
    let mut b = Builder {
        vars: Vec::new(),
        next_vr: 0,
    };

    b.block(VR_PARAMETERS);
    for row in PARAMS {
        let variability = if row.live {
            Variability::Tunable
        } else {
            Variability::Fixed
        };
        for e in row.elements() {
            let kind = match row.value {
                Value::Real { range, .. } => Kind::Real {
                    slot: RealSlot::Param(e),
                    unit: range.unit,
                    range: Some(range),
                },
                Value::Bool { .. } => Kind::Boolean(BoolSlot::Param(e)),
                Value::Int { .. } | Value::Gait { .. } => {
                    unreachable!("no integer parameters: add a Kind for `{}`", row.name)
                }
            };
            let description = row.element_description(e.index);
            b.push(
                e.name(),
                Causality::Parameter,
                variability,
                kind,
                description,
            );
        }
    }

    b.block(VR_INPUTS);
    for row in INPUTS {
        for e in row.elements() {
            let (variability, kind) = match row.value {
                Value::Real { range, .. } => (
                    Variability::Continuous,
                    Kind::Real {
                        slot: RealSlot::Input(e),
                        unit: range.unit,
                        range: Some(range),
                    },
                ),
                Value::Int { min, max, .. } => {
                    (Variability::Discrete, Kind::Integer { slot: e, min, max })
                }
                Value::Gait { .. } => (Variability::Discrete, Kind::Gait(e)),
                Value::Bool { .. } => {
                    unreachable!("no Boolean inputs: add a Kind for `{}`", row.name)
                }
            };
            let description = row.element_description(e.index);
            b.push(e.name(), Causality::Input, variability, kind, description);
        }
    }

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
        "the pitch the bias compensation subtracts from every hip command (the pitch filtered over pitchFilterTime, or the posture pitch with posturePitchCompensation on; 0 with biasCompensation off)",
    );
    for l in 0..LEG_COUNT {
        b.output_bool(
            format!("{}.held", leg_name(l)),
            OutputBool::Held(l),
            format!("the oscillator of {} is held at a stance/swing switch by the contact feedback (false with contactFeedback off)", leg_name(l)),
        );
    }
    for l in 0..LEG_COUNT {
        b.output(
            format!("{}.levellingOffset", leg_name(l)),
            O::LevellingOffset(l),
            length,
            format!("e of the levelling reflex for {}: how far its foot is lowered (negative: raised) for the roll (0 with levelling off)", leg_name(l)),
        );
    }
    for l in 0..LEG_COUNT {
        b.output(
            format!("{}.searchDepth", leg_name(l)),
            O::SearchDepth(l),
            length,
            format!("s of the touch-down search for {}: how far its foot reaches below its commanded height (0 with touchdownSearch off)", leg_name(l)),
        );
    }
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

    /// A value of `range` other than `avoid`, inside it.
    fn other_value(range: Range, avoid: f64) -> f64 {
        let v = range.min + 0.375 * (range.max - range.min);
        if v == avoid {
            range.min + 0.625 * (range.max - range.min)
        } else {
            v
        }
    }

    /// Adding a parameter or an input is one row of the controller's tables:
    /// every row is seen by the model description (name, unit, range, start),
    /// by the validation (an out-of-range value is refused by name), by the
    /// controller's state codec and by the FMU state (a changed value round-trips).
    #[test]
    fn every_row_is_in_the_xml_the_validation_and_both_codecs() {
        use crate::controller::table::{Element, Row};
        use crate::controller::{Controller, codec};
        use crate::frame::{Reader, Writer};

        let xml = super::super::model_description::xml();
        let base = Controller::new(Params::default(), Inputs::default()).unwrap();
        let state = base.state().clone();

        fn seen<T: Clone + 'static>(
            rows: &'static [Row<T>],
            default: &T,
            validate: fn(&T) -> Result<(), crate::controller::ConfigError>,
            round_trip: &dyn Fn(&T) -> T,
            xml: &str,
        ) {
            for row in rows {
                for e in row.elements() {
                    let name = e.name();
                    let var = VARIABLES.iter().find(|v| v.name == name);
                    let var = var.unwrap_or_else(|| panic!("{name} is not an FMU variable"));
                    let line = xml
                        .lines()
                        .skip_while(|l| !l.contains(&format!(r#"name="{name}""#)))
                        .nth(1)
                        .unwrap_or_else(|| panic!("{name} is not in the model description"));
                    assert!(line.contains("start="), "{name} has no start value: {line}");
                    let mut changed = default.clone();
                    match row.value {
                        Value::Real { range, .. } => {
                            assert!(
                                line.contains(&format!(
                                    r#"min="{}" max="{}""#,
                                    range.min, range.max
                                )),
                                "{name}: {line}"
                            );
                            if !range.unit.is_empty() {
                                assert!(
                                    line.contains(&format!(r#"unit="{}""#, range.unit)),
                                    "{name}: {line}"
                                );
                            }
                            let mut bad = default.clone();
                            e.set_real(&mut bad, range.max * 2.0 + 1.0);
                            let err = validate(&bad).expect_err(&name).to_string();
                            assert!(err.contains(&format!("`{name}`")), "{name}: {err}");
                            e.set_real(&mut bad, f64::NAN);
                            assert!(validate(&bad).is_err(), "{name} = NaN accepted");
                            e.set_real(&mut changed, other_value(range, e.real(default)));
                            assert_eq!(e.real(&round_trip(&changed)), e.real(&changed), "{name}");
                        }
                        Value::Int { min, max, .. } => {
                            assert!(
                                line.contains(&format!(r#"min="{min}" max="{max}""#)),
                                "{name}: {line}"
                            );
                            assert!(
                                e.check_integer(max + 1).is_err()
                                    && e.check_integer(min - 1).is_err()
                            );
                            let mut bad = default.clone();
                            let Value::Int { set, .. } = row.value else {
                                unreachable!()
                            };
                            set(&mut bad, e.index, max + 1);
                            assert!(validate(&bad).unwrap_err().to_string().contains(&name));
                            let v = if e.integer(default) == max { min } else { max };
                            e.set_integer(&mut changed, v).unwrap();
                            assert_eq!(e.integer(&round_trip(&changed)), v, "{name}");
                        }
                        Value::Bool { .. } => {
                            assert!(line.contains("<Boolean"), "{name}: {line}");
                            e.set_boolean(&mut changed, !e.boolean(default));
                            assert_eq!(
                                e.boolean(&round_trip(&changed)),
                                !e.boolean(default),
                                "{name}"
                            );
                        }
                        Value::Gait { .. } => {
                            assert!(line.contains("<Enumeration"), "{name}: {line}");
                            assert!(e.check_integer(5).is_err() && e.check_integer(0).is_err());
                            let v = if e.integer(default) == 4 { 1 } else { 4 };
                            e.set_integer(&mut changed, v).unwrap();
                            assert_eq!(e.integer(&round_trip(&changed)), v, "{name}");
                        }
                    }
                    let _: Element<T> = e;
                    assert!(var.start().is_some(), "{name}");
                }
            }
        }

        // The controller's codec, and the FMU state's tables (Model::encode).
        let p_codec = |p: &Params| {
            codec::decode(&codec::encode(p, base.inputs(), &state))
                .unwrap()
                .0
        };
        let i_codec = |i: &Inputs| {
            codec::decode(&codec::encode(base.params(), i, &state))
                .unwrap()
                .1
        };
        let model_trip = |m: super::super::model::Model| {
            let mut w = Writer::default();
            m.encode(&mut w);
            let bytes = w.into_bytes();
            super::super::model::Model::decode(&mut Reader::new(&bytes), 2).unwrap()
        };
        let p_model = |p: &Params| {
            let mut m = super::super::model::Model::default();
            m.params = p.clone();
            model_trip(m).params
        };
        let i_model = |i: &Inputs| {
            let mut m = super::super::model::Model::default();
            m.inputs = i.clone();
            model_trip(m).inputs
        };
        seen(PARAMS, &Params::default(), Params::validate, &p_codec, &xml);
        seen(INPUTS, &Inputs::default(), Inputs::validate, &i_codec, &xml);
        seen(PARAMS, &Params::default(), Params::validate, &p_model, &xml);
        seen(INPUTS, &Inputs::default(), Inputs::validate, &i_model, &xml);
        let settable = VARIABLES
            .iter()
            .filter(|v| v.causality != Causality::Output)
            .count();
        let elements: usize = PARAMS.iter().map(|r| r.scope.count()).sum::<usize>()
            + INPUTS.iter().map(|r| r.scope.count()).sum::<usize>();
        assert_eq!(
            settable, elements,
            "every parameter and input comes from a row"
        );
    }
}
