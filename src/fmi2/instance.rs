//! One FMU instance: the FMI 2.0 co-simulation state machine (spec 4.2.4,
//! Fig. 10), value references, statuses and logging, around a [`Model`].
//!
//! Every instance owns all of its data: instances are independent, and the
//! FMU has no mutable global state (`canBeInstantiatedOnlyOncePerProcess="false"`).
//!
//! This FMU's contract is stricter than the standard's: every `fmi2Error`
//! leaves the instance as it was before the call (a value that is rejected is
//! not applied, a call in the wrong state changes nothing), so the instance
//! can go on being used. Only `fmi2Fatal` (a panic caught at the boundary)
//! ends it: after that only `fmi2FreeInstance` is accepted.

use std::fmt;

use fmi_sys::fmi2::{
    fmi2Status, fmi2Status_fmi2Discard, fmi2Status_fmi2Error, fmi2Status_fmi2OK,
    fmi2Status_fmi2Warning,
};

use crate::controller::{Gait, Leg, Outputs};

use super::logging::{Category, Logger};
use super::model::Model;
use super::variables::{self, BoolSlot, Causality, Kind, RealSlot, Variability, Variable};

/// The states of the FMI 2.0 co-simulation state machine that a synchronous
/// FMU can be in (`stepInProgress`, `stepFailed` and `stepCanceled` never
/// happen: `fmi2DoStep` finishes before it returns, and a failed step leaves
/// the instance in `stepComplete` with its state unchanged).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    /// After a panic caught at the boundary.
    Fatal = 4,
}

impl Phase {
    const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The phase of a code written by [`Phase::code`]; `Fatal` is never stored.
    #[must_use]
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Self::Instantiated),
            1 => Some(Self::InitializationMode),
            2 => Some(Self::StepComplete),
            3 => Some(Self::Terminated),
            _ => None,
        }
    }

    #[must_use]
    pub const fn code(self) -> u8 {
        self as u8
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Instantiated => "Instantiated",
            Self::InitializationMode => "Initialization Mode",
            Self::StepComplete => "Step Complete",
            Self::Terminated => "Terminated",
            Self::Fatal => "Fatal",
        })
    }
}

/// A set of [`Phase`]s: where a call is allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Phases(u8);

impl Phases {
    pub const INSTANTIATED: Self = Self(Phase::Instantiated.bit());
    pub const INITIALIZATION: Self = Self(Phase::InitializationMode.bit());
    pub const STEP_COMPLETE: Self = Self(Phase::StepComplete.bit());
    /// Instantiated, Initialization Mode, Step Complete, Terminated: every
    /// phase of a live instance.
    pub const ALIVE: Self = Self(0b1111);
    /// Where `fmi2Set*` is allowed (per variable, see [`Instance::check_settable`]).
    pub const SETTABLE: Self = Self(0b0111);
    /// Where `fmi2Get*` is allowed.
    pub const GETTABLE: Self = Self(0b1110);
    /// Step Complete and Terminated (the `fmi2Get*Status` functions).
    pub const AFTER_INIT: Self = Self(0b1100);
    /// Every phase, `Fatal` included (`fmi2FreeInstance`).
    pub const ANY: Self = Self(0b1_1111);

    #[must_use]
    pub const fn contains(self, phase: Phase) -> bool {
        self.0 & phase.bit() != 0
    }
}

impl fmt::Display for Phases {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let all = [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::StepComplete,
            Phase::Terminated,
            Phase::Fatal,
        ];
        let names: Vec<String> = all
            .iter()
            .filter(|p| self.contains(**p))
            .map(ToString::to_string)
            .collect();
        f.write_str(&names.join(", "))
    }
}

/// Relative tolerance with which `fmi2DoStep` compares the importer's
/// `currentCommunicationPoint` with its own time (fmpy sends e.g.
/// 0.10000000000000003 for 0.1): |t − time| ≤ 1e-9·max(|time|, h).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// First field of every live instance: a cheap guard against a stale or
/// foreign `fmi2Component`.
pub const INSTANCE_MAGIC: u64 = 0x5143_5047_494e_5354; // "QCPGINST"

/// The experiment as a person reads it, e.g. "startTime = 0 s, stopTime = 10 s,
/// tolerance = 0.0001 (not used: fixed-step RK4)"; an undefined value is
/// "not defined".
#[must_use]
pub fn experiment_text(start: f64, stop: Option<f64>, tolerance: Option<f64>) -> String {
    let stop = stop.map_or_else(|| "not defined".to_owned(), |s| format!("{s} s"));
    let tolerance = tolerance.map_or_else(|| "not defined".to_owned(), |t| t.to_string());
    format!(
        "startTime = {start} s, stopTime = {stop}, tolerance = {tolerance} (not used: fixed-step RK4)"
    )
}

/// One FMU instance.
#[derive(Debug)]
pub struct Instance {
    pub magic: u64,
    pub logger: Logger,
    pub phase: Phase,
    /// From `fmi2SetupExperiment`.
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// The FMU's time: the end of the last step (or `start_time`).
    pub time: f64,
    pub model: Model,
}

/// The result of a call: a status, the message having been logged.
pub type Status = fmi2Status;

impl Instance {
    #[must_use]
    pub fn new(logger: Logger) -> Self {
        Self {
            magic: INSTANCE_MAGIC,
            logger,
            phase: Phase::Instantiated,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            model: Model::default(),
        }
    }

    /// Logs an error of `call` and returns `fmi2Error`.
    #[cold]
    pub fn error(&self, call: &str, message: impl fmt::Display) -> Status {
        self.logger
            .status(fmi2Status_fmi2Error, || format!("{call}: {message}"));
        fmi2Status_fmi2Error
    }

    /// Logs a discard of `call` and returns `fmi2Discard`.
    #[cold]
    fn discard(&self, call: &str, message: impl fmt::Display) -> Status {
        self.logger
            .status(fmi2Status_fmi2Discard, || format!("{call}: {message}"));
        fmi2Status_fmi2Discard
    }

    /// `fmi2Error` unless `call` is allowed in the current phase.
    pub fn check_phase(&self, call: &str, allowed: Phases) -> Result<(), Status> {
        if allowed.contains(self.phase) {
            Ok(())
        } else {
            Err(self.error(
                call,
                format_args!("not allowed in state {}; allowed in: {allowed}", self.phase),
            ))
        }
    }

    // ---- life cycle ------------------------------------------------------

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        const CALL: &str = "fmi2SetupExperiment";
        if !start.is_finite() {
            return self.error(CALL, format_args!("startTime = {start} must be finite"));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return self.error(
                CALL,
                format_args!("stopTime = {stop} must be finite and >= startTime = {start}"),
            );
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.logger
            .event(|| format!("{CALL}: {}", experiment_text(start, stop, tolerance)));
        fmi2Status_fmi2OK
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        self.phase = Phase::InitializationMode;
        self.logger
            .event(|| "fmi2EnterInitializationMode".to_owned());
        fmi2Status_fmi2OK
    }

    /// Creates the controller; invalid parameter combinations are reported
    /// here, and the instance stays in Initialization Mode so that they can be
    /// corrected.
    pub fn exit_initialization_mode(&mut self) -> Status {
        const CALL: &str = "fmi2ExitInitializationMode";
        if let Err(e) = self.model.initialize() {
            return self.error(CALL, format_args!("invalid parameters or inputs: {e}"));
        }
        self.time = self.start_time;
        self.phase = Phase::StepComplete;
        self.logger
            .event(|| format!("{CALL}: controller initialized at t = {} s", self.time));
        self.warn_of_gait(CALL, self.model.inputs.effective_gait(), self.time)
    }

    /// Logs the gait's caveat ([`Gait::caveat`]) as a warning when it has one:
    /// fmi2Warning then, else fmi2OK.
    fn warn_of_gait(&self, call: &str, gait: Gait, t: f64) -> Status {
        let Some(caveat) = gait.caveat() else {
            return fmi2Status_fmi2OK;
        };
        self.logger.status(fmi2Status_fmi2Warning, || {
            format!(
                "{call}: the {} is chosen at t = {t} s; it is not held: {caveat}",
                gait.name()
            )
        });
        fmi2Status_fmi2Warning
    }

    pub fn terminate(&mut self) -> Status {
        self.phase = Phase::Terminated;
        self.logger
            .event(|| format!("fmi2Terminate at t = {} s", self.time));
        fmi2Status_fmi2OK
    }

    /// Back to the state after `fmi2Instantiate` (start values, no
    /// experiment); the logging settings are kept.
    pub fn reset(&mut self) -> Status {
        self.phase = Phase::Instantiated;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.model = Model::default();
        self.logger
            .event(|| "fmi2Reset: back to the start values".to_owned());
        fmi2Status_fmi2OK
    }

    /// `fmi2DoStep`: checks the communication point against the FMU's time
    /// and the step size, then advances the controller by `h` with the values
    /// set since the last step. Returns `fmi2Warning` (logged in
    /// `logStatusWarning`) for a step during which the amplitude adjustment of
    /// eq. (8) became clamped or the gait changed to one with a caveat
    /// ([`Gait::caveat`]), `fmi2OK` otherwise.
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        const CALL: &str = "fmi2DoStep";
        self.logger.trace(|| {
            format!("{CALL}(currentCommunicationPoint = {t}, communicationStepSize = {h})")
        });
        if !(h.is_finite() && h > 0.0) {
            return self.error(
                CALL,
                format_args!("communicationStepSize = {h} s is invalid: it must be finite and > 0"),
            );
        }
        let tolerance = TIME_TOLERANCE * self.time.abs().max(h);
        if !(t.is_finite() && (t - self.time).abs() <= tolerance) {
            return self.error(
                CALL,
                format_args!(
                    "currentCommunicationPoint = {t} s does not match the FMU's time {} s (tolerance {tolerance:e} s); \
                     steps must follow each other (after fmi2SetFMUstate, from the restored time)",
                    self.time
                ),
            );
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + tolerance
        {
            return self.error(
                CALL,
                format_args!("a step to t = {} s goes past stopTime = {stop} s", t + h),
            );
        }
        let gait_before = self.model.controller_gait();
        let report = match self.model.step(h) {
            Ok(report) => report,
            Err(e) => {
                return self.error(
                    CALL,
                    format_args!("step from t = {t} s by {h} s failed: {e}"),
                );
            }
        };
        self.time = t + h;
        let gait = self.model.inputs.effective_gait();
        let mut status = fmi2Status_fmi2OK;
        if gait_before != Some(gait) {
            self.logger
                .event(|| format!("{CALL}: gait change to {} at t = {t} s", gait.name()));
            status = self.warn_of_gait(CALL, gait, t);
        }
        if report.clamp_started.iter().any(|&c| c) {
            self.logger.status(fmi2Status_fmi2Warning, || {
                let legs: Vec<&str> = Leg::ALL.iter().filter(|l| report.clamp_started[**l as usize]).map(|l| l.name()).collect();
                format!(
                    "{CALL}: the hip amplitude of {} reached amplitudeLimit = {} rad between t = {t} s and {} s: \
                     eq. (8) or steering asked for more (see <leg>.amplitudeClamped)",
                    legs.join(", "),
                    self.model.params.amplitude_limit_rad,
                    self.time
                )
            });
            return fmi2Status_fmi2Warning;
        }
        status
    }

    // ---- values ----------------------------------------------------------

    /// The variable of `vr` if it has FMI type `type_name`, else the error.
    fn variable(&self, call: &str, vr: u32, type_name: &str) -> Result<&'static Variable, Status> {
        match variables::find(vr) {
            Some(v)
                if v.type_name() == type_name
                    || (type_name == "Integer" && v.type_name() == "Enumeration") =>
            {
                Ok(v)
            }
            Some(v) => Err(self.error(
                call,
                format_args!(
                    "value reference {vr} is `{}`, of type {}, not {type_name}",
                    v.name,
                    v.type_name()
                ),
            )),
            None => Err(self.error(
                call,
                format_args!("unknown value reference {vr}: no {type_name} variable has it"),
            )),
        }
    }

    /// Whether `var` may be set in the current phase (FMI 2.0 spec 3.2.3 and
    /// 4.2.4: parameters before the end of initialization, inputs and tunable
    /// parameters also in Step Complete; outputs never).
    fn check_settable(&self, call: &str, var: &Variable) -> Result<(), Status> {
        let ok = match var.causality {
            Causality::Output => {
                return Err(self.error(
                    call,
                    format_args!("`{}` is an output and cannot be set", var.name),
                ));
            }
            Causality::Input => true,
            Causality::Parameter => {
                self.phase != Phase::StepComplete || var.variability == Variability::Tunable
            }
        };
        if ok {
            Ok(())
        } else {
            Err(self.error(
                call,
                format_args!(
                    "`{}` is a fixed parameter: it can be set only before fmi2ExitInitializationMode (state is {})",
                    var.name, self.phase
                ),
            ))
        }
    }

    pub fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> Status {
        const CALL: &str = "fmi2GetReal";
        let mut outputs = None;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = match self.variable(CALL, *vr, "Real") {
                Ok(v) => v,
                Err(s) => return s,
            };
            let Kind::Real { slot, .. } = var.kind else {
                return self.error(CALL, "internal: not a Real");
            };
            if let RealSlot::Output(_) = slot
                && let Err(status) = self.compute_outputs_once(CALL, var, &mut outputs)
            {
                return status;
            }
            *value = self.model.real(slot, outputs.as_deref());
        }
        fmi2Status_fmi2OK
    }

    /// The model's outputs, computed at the first output variable a get call
    /// reads (`var`) and kept in `outputs` for the rest of the call.
    fn compute_outputs_once<'m>(
        &'m self,
        call: &str,
        var: &Variable,
        outputs: &mut Option<std::borrow::Cow<'m, Outputs>>,
    ) -> Result<(), Status> {
        if outputs.is_none() {
            match self.model.outputs() {
                Ok(o) => *outputs = Some(o),
                Err(e) => {
                    return Err(self.error(
                        call,
                        format_args!("`{}` cannot be computed yet: {e}", var.name),
                    ));
                }
            }
        }
        Ok(())
    }

    pub fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> Status {
        const CALL: &str = "fmi2GetInteger";
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            match self.variable(CALL, *vr, "Integer").map(|v| v.kind) {
                Ok(Kind::Gait(slot) | Kind::Integer { slot, .. }) => {
                    // Every integer's range lies inside i32 (checked when set).
                    *value = i32::try_from(slot.integer(&self.model.inputs)).unwrap_or(i32::MAX);
                }
                Ok(_) => return self.error(CALL, "internal: not an Integer"),
                Err(s) => return s,
            }
        }
        fmi2Status_fmi2OK
    }

    pub fn get_boolean(&self, vrs: &[u32], values: &mut [i32]) -> Status {
        const CALL: &str = "fmi2GetBoolean";
        let mut outputs = None;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = match self.variable(CALL, *vr, "Boolean") {
                Ok(v) => v,
                Err(s) => return s,
            };
            let Kind::Boolean(slot) = var.kind else {
                return self.error(CALL, "internal: not a Boolean");
            };
            if let BoolSlot::Output(_) = slot
                && let Err(status) = self.compute_outputs_once(CALL, var, &mut outputs)
            {
                return status;
            }
            *value = i32::from(self.model.boolean(slot, outputs.as_deref()));
        }
        fmi2Status_fmi2OK
    }

    /// Sets Real parameters or inputs. All values are checked first (settable
    /// now, finite, inside the variable's range, and in Step Complete their
    /// combination with the parameters); if any is not, each bad one is logged
    /// with its name, value and valid range, none is applied, and the call
    /// returns `fmi2Error`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        const CALL: &str = "fmi2SetReal";
        let mut status = fmi2Status_fmi2OK;
        for (vr, value) in vrs.iter().zip(values) {
            if let Err(s) = self.check_real(CALL, *vr, *value) {
                status = s;
            }
        }
        if status != fmi2Status_fmi2OK {
            return status;
        }
        let updates = vrs
            .iter()
            .zip(values)
            .filter_map(|(vr, value)| match variables::find(*vr) {
                Some(Variable {
                    kind: Kind::Real { slot, .. },
                    ..
                }) => Some((*slot, *value)),
                _ => None,
            });
        match self.model.set_reals(updates) {
            Ok(()) => fmi2Status_fmi2OK,
            Err(e) => self.error(CALL, format_args!("{e}; the values were not applied")),
        }
    }

    fn check_real(&self, call: &str, vr: u32, value: f64) -> Result<(), Status> {
        let var = self.variable(call, vr, "Real")?;
        self.check_settable(call, var)?;
        if let Kind::Real {
            range: Some(range), ..
        } = var.kind
            && let Err(e) = range.check(&var.name, value)
        {
            return Err(self.error(call, format_args!("{e}; the value was not applied")));
        }
        Ok(())
    }

    /// Sets Integer and Enumeration inputs (`gait`, values 1..=4); like
    /// [`Instance::set_real`]: all are checked first, none is applied if one is bad.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        const CALL: &str = "fmi2SetInteger";
        let mut updates = Vec::with_capacity(vrs.len());
        let mut status = fmi2Status_fmi2OK;
        for (vr, value) in vrs.iter().zip(values) {
            let checked = self.variable(CALL, *vr, "Integer").and_then(|var| {
                self.check_settable(CALL, var)?;
                let (Kind::Gait(slot) | Kind::Integer { slot, .. }) = var.kind else {
                    return Err(self.error(CALL, "internal: not an Integer"));
                };
                slot.check_integer(i64::from(*value))
                    .map(|()| (slot, i64::from(*value)))
                    .map_err(|e| self.error(CALL, format_args!("{e}; the value was not applied")))
            });
            match checked {
                Ok(u) => updates.push(u),
                Err(s) => status = s,
            }
        }
        if status != fmi2Status_fmi2OK {
            return status;
        }
        for (slot, value) in updates {
            if let Err(e) = self.model.set_integer(slot, value) {
                return self.error(CALL, format_args!("{e}; the value was not applied"));
            }
        }
        status
    }

    /// Sets Boolean parameters: 0 (fmi2False) or 1 (fmi2True); like [`Instance::set_real`].
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        const CALL: &str = "fmi2SetBoolean";
        let mut status = fmi2Status_fmi2OK;
        for (vr, value) in vrs.iter().zip(values) {
            let checked = self.variable(CALL, *vr, "Boolean").and_then(|var| {
                self.check_settable(CALL, var)?;
                if matches!(*value, 0 | 1) {
                    Ok(())
                } else {
                    Err(self.error(
                        CALL,
                        format_args!("`{}` = {value} is not a Boolean: valid are 0 (fmi2False) and 1 (fmi2True); the value was not applied", var.name),
                    ))
                }
            });
            if let Err(s) = checked {
                status = s;
            }
        }
        if status != fmi2Status_fmi2OK {
            return status;
        }
        for (vr, value) in vrs.iter().zip(values) {
            if let Some(Variable {
                kind: Kind::Boolean(slot),
                ..
            }) = variables::find(*vr)
            {
                self.model.set_boolean(*slot, *value == 1);
            }
        }
        fmi2Status_fmi2OK
    }

    /// There are no String variables: any value reference is unknown.
    pub fn no_strings(&self, call: &str, vrs: &[u32]) -> Status {
        match vrs.first() {
            None => fmi2Status_fmi2OK,
            Some(vr) => self.error(
                call,
                format_args!("unknown value reference {vr}: this FMU has no String variables"),
            ),
        }
    }

    // ---- status ------------------------------------------------------------

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: the FMU's time.
    pub fn last_successful_time(&self) -> f64 {
        self.time
    }

    /// A status kind this synchronous FMU does not provide.
    pub fn status_not_available(&self, call: &str, kind: u32) -> Status {
        self.discard(
            call,
            format_args!("status kind {kind} is not available: fmi2DoStep is synchronous and never returns fmi2Pending"),
        )
    }

    /// Unsupported optional functions (their capability flags are false).
    pub fn unsupported(&self, call: &str, capability: &str) -> Status {
        self.error(
            call,
            format_args!("not supported by this FMU ({capability})"),
        )
    }

    /// Categories named in `fmi2SetDebugLogging`, or the unknown name.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&std::ffi::CStr]) -> Status {
        const CALL: &str = "fmi2SetDebugLogging";
        let mut categories = Vec::with_capacity(names.len());
        for name in names {
            match Category::from_name(name) {
                Some(c) => categories.push(c),
                None => {
                    let known: Vec<_> = Category::ALL
                        .iter()
                        .map(|c| c.name().to_string_lossy())
                        .collect();
                    return self.error(
                        CALL,
                        format_args!(
                            "unknown log category {name:?}; known are {}",
                            known.join(", ")
                        ),
                    );
                }
            }
        }
        self.logger.set(on, &categories);
        fmi2Status_fmi2OK
    }
}

#[cfg(test)]
mod tests {
    use super::experiment_text;

    #[test]
    fn the_experiment_is_logged_as_a_person_writes_it() {
        assert_eq!(
            experiment_text(0.0, None, Some(1e-4)),
            "startTime = 0 s, stopTime = not defined, tolerance = 0.0001 (not used: fixed-step RK4)"
        );
        let both = experiment_text(0.5, Some(10.0), None);
        assert_eq!(
            both,
            "startTime = 0.5 s, stopTime = 10 s, tolerance = not defined (not used: fixed-step RK4)"
        );
        assert!(!both.contains("Some") && !both.contains("None"));
    }
}
