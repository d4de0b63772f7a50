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

use crate::controller::codec::{V1_INPUT_ROWS, V1_PARAM_ROWS};
use crate::controller::params::check_stiffness;
use crate::controller::table::{self, Element};
use crate::controller::{
    ConfigError, Controller, Gait, INPUTS, Inputs, Outputs, PARAMS, Params, StepReport,
};
use crate::frame::{Reader, Writer, bad};

use super::state::SnapshotError;
use super::variables::{BoolSlot, RealSlot};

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
        self.controller
            .as_ref()
            .map(|c| c.inputs().effective_gait())
    }

    /// The value of a Real variable (`slot` of `var.kind`).
    pub fn real(&self, slot: RealSlot, outputs: Option<&Outputs>) -> f64 {
        match slot {
            RealSlot::Param(f) => f.real(&self.params),
            RealSlot::Input(f) => f.real(&self.inputs),
            RealSlot::Output(f) => outputs.map_or(f64::NAN, |o| f.get(o)),
        }
    }

    /// The value of a Boolean variable.
    pub fn boolean(&self, slot: BoolSlot, outputs: Option<&Outputs>) -> bool {
        match slot {
            BoolSlot::Param(f) => f.boolean(&self.params),
            BoolSlot::Output(f) => outputs.is_some_and(|o| f.get(o)),
        }
    }

    /// Sets a Real parameter or input; the caller has checked its range.
    pub fn set_real(&mut self, slot: RealSlot, value: f64) {
        match slot {
            RealSlot::Param(f) => f.set_real(&mut self.params, value),
            RealSlot::Input(f) => f.set_real(&mut self.inputs, value),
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
            f.set_boolean(&mut self.params, value);
        }
    }

    /// Sets an Integer or Enumeration input (`gait`); nothing changes on error.
    pub fn set_integer(&mut self, slot: Element<Inputs>, value: i64) -> Result<(), ConfigError> {
        slot.set_integer(&mut self.inputs, value)
    }

    /// Writes the values set (the rows of [`PARAMS`] and [`INPUTS`], through
    /// [`table::encode`]), then 0, or 1 and [`Controller::encode`] as a block.
    pub fn encode(&self, w: &mut Writer) {
        table::encode(PARAMS, &self.params, w);
        table::encode(INPUTS, &self.inputs, w);
        match &self.controller {
            None => w.u8(0),
            Some(c) => {
                w.u8(1);
                w.block(&c.encode());
            }
        }
    }

    /// Reads what [`Model::encode`] wrote (`version` 2 of the FMU state; in
    /// version 1 the tables had no row counts), checking every value against
    /// its range.
    pub fn decode(r: &mut Reader, version: u16) -> Result<Self, SnapshotError> {
        let mut model = Self::default();
        if version == 1 {
            table::decode_values(&PARAMS[..V1_PARAM_ROWS], r, &mut model.params)?;
            table::decode_values(&INPUTS[..V1_INPUT_ROWS], r, &mut model.inputs)?;
        } else {
            table::decode(PARAMS, "parameters", r, &mut model.params)?;
            table::decode(INPUTS, "inputs", r, &mut model.inputs)?;
        }
        table::check(PARAMS, &model.params).map_err(SnapshotError::Invalid)?;
        table::check(INPUTS, &model.inputs).map_err(SnapshotError::Invalid)?;
        match r.u8("controller flag")? {
            0 => {}
            1 => {
                let controller = Controller::decode(r.block("controller")?)?;
                check_stiffness(&model.params, &model.inputs).map_err(SnapshotError::Invalid)?;
                model.outputs = controller.outputs();
                model.controller = Some(controller);
            }
            b => return Err(bad("controller flag", b).into()),
        }
        Ok(model)
    }
}
