//! The model behind the FMI plumbing: the controller, the values set through
//! the FMI, and the outputs at the last communication point. Nothing here
//! knows about FMI states, statuses or C pointers (that is [`super::instance`]).
//!
//! Values set between communication points are held here and handed to the
//! [`Controller`] at the start of the next [`Model::step`]: the inputs (and
//! tunable parameters) in effect over a step are those at its start, as FMI 2.0
//! co-simulation defines. The outputs are computed at the end of each step (and
//! at `fmi2ExitInitializationMode`) and kept: setting an input does not change
//! the outputs until the next `fmi2DoStep`. So no output depends directly on an
//! input (`dependencies=""` in `<ModelStructure>`), and the controller alone
//! holds everything the outputs are computed from, which makes a restored FMU
//! state reproduce them bit for bit.

use crate::controller::params::check_stiffness;
use crate::controller::{ConfigError, Controller, Gait, Inputs, Outputs, Params, StepReport};

use super::variables::{BoolSlot, Causality, Kind, RealSlot, VARIABLES, Variable};

/// Parameters and inputs as set, the controller once initialized, and the outputs.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// Parameters as set through the FMI (the controller's after the next step).
    pub params: Params,
    /// Inputs as set through the FMI (the controller's after the next step).
    pub inputs: Inputs,
    /// Created at `fmi2ExitInitializationMode`.
    controller: Option<Controller>,
    /// At the last communication point.
    outputs: Outputs,
}

/// Why [`Model::decode`] refused bytes.
pub type DecodeError = String;

impl Model {
    #[must_use]
    pub fn initialized(&self) -> bool {
        self.controller.is_some()
    }

    /// Creates the controller from the values set (`fmi2ExitInitializationMode`).
    /// Invalid combinations of parameters are reported here; nothing changes on error.
    pub fn initialize(&mut self) -> Result<(), ConfigError> {
        let controller = Controller::new(self.params.clone(), self.inputs.clone())?;
        self.outputs = controller.outputs();
        self.controller = Some(controller);
        Ok(())
    }

    /// The outputs: those of the last communication point once initialized,
    /// else those that initialization would give with the values set so far
    /// (`fmi2GetReal` in Initialization Mode, for the InitialUnknowns).
    pub fn outputs(&self) -> Result<std::borrow::Cow<'_, Outputs>, ConfigError> {
        match self.controller {
            Some(_) => Ok(std::borrow::Cow::Borrowed(&self.outputs)),
            None => Ok(std::borrow::Cow::Owned(
                Controller::new(self.params.clone(), self.inputs.clone())?.outputs(),
            )),
        }
    }

    /// One communication step of `h` seconds with the values set so far.
    pub fn step(&mut self, h: f64) -> Result<StepReport, String> {
        let controller = self
            .controller
            .as_mut()
            .ok_or("the controller is not initialized")?;
        if controller.params() != &self.params {
            controller
                .set_params(self.params.clone())
                .map_err(|e| e.to_string())?;
        }
        if controller.inputs() != &self.inputs {
            controller
                .set_inputs(self.inputs.clone())
                .map_err(|e| e.to_string())?;
        }
        let report = controller.step(h).map_err(|e| e.to_string())?;
        self.outputs = controller.outputs();
        Ok(report)
    }

    /// The gait the controller last stepped with, once initialized.
    #[must_use]
    pub fn controller_gait(&self) -> Option<Gait> {
        self.controller.as_ref().map(|c| c.inputs().gait)
    }

    /// The value of a Real variable (`slot` of `var.kind`).
    pub fn real(&self, slot: RealSlot, outputs: Option<&Outputs>) -> f64 {
        match slot {
            RealSlot::Param(f) => f.get(&self.params),
            RealSlot::Input(f) => f.get(&self.inputs),
            RealSlot::Output(f) => outputs.map_or(f64::NAN, |o| f.get(o)),
        }
    }

    /// The value of a Boolean variable.
    pub fn boolean(&self, slot: BoolSlot, outputs: Option<&Outputs>) -> bool {
        match slot {
            BoolSlot::Param(f) => f.get(&self.params),
            BoolSlot::Output(f) => outputs.is_some_and(|o| f.get(o)),
        }
    }

    /// Sets a Real parameter or input; the caller has checked its range.
    pub fn set_real(&mut self, slot: RealSlot, value: f64) {
        match slot {
            RealSlot::Param(f) => f.set(&mut self.params, value),
            RealSlot::Input(f) => f.set(&mut self.inputs, value),
            RealSlot::Output(_) => {}
        }
    }

    /// Sets Real parameters and inputs whose ranges the caller has checked,
    /// all or none. Once initialized, the combination with the parameters is
    /// checked too (the internal step must stay stable for new frequencies,
    /// [`check_stiffness`]); before, that waits for [`Model::initialize`].
    pub fn set_reals(
        &mut self,
        values: impl Iterator<Item = (RealSlot, f64)>,
    ) -> Result<(), ConfigError> {
        let mut candidate = Self {
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            controller: None,
            outputs: Outputs::default(),
        };
        values.for_each(|(slot, v)| candidate.set_real(slot, v));
        if self.initialized() {
            check_stiffness(&candidate.params, &candidate.inputs)?;
        }
        self.params = candidate.params;
        self.inputs = candidate.inputs;
        Ok(())
    }

    /// Sets a Boolean parameter.
    pub fn set_boolean(&mut self, slot: BoolSlot, value: bool) {
        if let BoolSlot::Param(f) = slot {
            f.set(&mut self.params, value);
        }
    }

    pub fn set_gait(&mut self, gait: Gait) {
        self.inputs.gait = gait;
    }

    /// Appends the values set (every parameter and input of the variable
    /// table, in table order: Real as f64 LE, Boolean and gait as u8), then
    /// 0, or 1, the length (u32 LE) and [`Controller::encode`].
    pub fn encode(&self, out: &mut Vec<u8>) {
        for v in settable() {
            match v.kind {
                Kind::Real { slot, .. } => {
                    out.extend_from_slice(&self.real(slot, None).to_le_bytes())
                }
                Kind::Boolean(slot) => out.push(u8::from(self.boolean(slot, None))),
                Kind::Gait => out.push(self.inputs.gait as u8),
            }
        }
        match &self.controller {
            None => out.push(0),
            Some(c) => {
                let bytes = c.encode();
                out.push(1);
                out.extend_from_slice(
                    &u32::try_from(bytes.len()).unwrap_or(u32::MAX).to_le_bytes(),
                );
                out.extend_from_slice(&bytes);
            }
        }
    }

    /// Reads what [`Model::encode`] wrote from the start of `bytes`, checking
    /// every value against its range; returns the model and the bytes read.
    pub fn decode(bytes: &[u8]) -> Result<(Self, usize), DecodeError> {
        let mut model = Self::default();
        let mut pos = 0;
        let mut take = |n: usize| -> Result<&[u8], DecodeError> {
            let s = bytes
                .get(pos..pos + n)
                .ok_or_else(|| "the state buffer is truncated".to_owned())?;
            pos += n;
            Ok(s)
        };
        for v in settable() {
            match v.kind {
                Kind::Real { slot, range, .. } => {
                    let x = f64::from_le_bytes(take(8)?.try_into().map_err(|_| "truncated")?);
                    if let Some(r) = range {
                        r.check(&v.name, x).map_err(|e| e.to_string())?;
                    }
                    model.set_real(slot, x);
                }
                Kind::Boolean(slot) => match take(1)?[0] {
                    b @ (0 | 1) => model.set_boolean(slot, b == 1),
                    b => return Err(format!("`{}` holds {b}, not a Boolean", v.name)),
                },
                Kind::Gait => {
                    let g = Gait::from_value(i64::from(take(1)?[0])).map_err(|e| e.to_string())?;
                    model.set_gait(g);
                }
            }
        }
        match take(1)?[0] {
            0 => {}
            1 => {
                let len =
                    u32::from_le_bytes(take(4)?.try_into().map_err(|_| "truncated")?) as usize;
                let controller = Controller::decode(take(len)?).map_err(|e| e.to_string())?;
                check_stiffness(&model.params, &model.inputs).map_err(|e| e.to_string())?;
                model.outputs = controller.outputs();
                model.controller = Some(controller);
            }
            b => return Err(format!("the controller flag holds {b}, not 0 or 1")),
        }
        Ok((model, pos))
    }
}

/// The parameters and inputs, in table order.
fn settable() -> impl Iterator<Item = &'static Variable> {
    VARIABLES
        .iter()
        .filter(|v| v.causality != Causality::Output)
}
