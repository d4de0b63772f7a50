//! Logging through the importer's `fmi2CallbackLogger`, filtered by the
//! categories of `<LogCategories>` (FMI 2.0 spec 2.1.5, `fmi2SetDebugLogging`).
//!
//! Defaults at `fmi2Instantiate`: `logStatusError` and `logStatusFatal` are on
//! whatever `loggingOn` says (a call that fails says why), every other category
//! is on exactly when `loggingOn` is true. `fmi2SetDebugLogging` then sets the
//! listed categories (all of them when none is listed) to `loggingOn`, errors
//! included. A message is formatted only when its category is on, so nothing
//! is logged or formatted on the hot path unless asked.

use std::ffi::{CStr, CString, c_char};

use fmi_sys::fmi2::{
    fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status, fmi2Status_fmi2Discard,
    fmi2Status_fmi2Error, fmi2Status_fmi2Fatal, fmi2Status_fmi2OK, fmi2Status_fmi2Warning,
};

/// A log category of the model description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Events,
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
    All,
}

impl Category {
    /// In `<LogCategories>` order.
    pub const ALL: [Category; 6] = [
        Self::Events,
        Self::StatusWarning,
        Self::StatusDiscard,
        Self::StatusError,
        Self::StatusFatal,
        Self::All,
    ];

    #[must_use]
    pub const fn name(self) -> &'static CStr {
        match self {
            Self::Events => c"logEvents",
            Self::StatusWarning => c"logStatusWarning",
            Self::StatusDiscard => c"logStatusDiscard",
            Self::StatusError => c"logStatusError",
            Self::StatusFatal => c"logStatusFatal",
            Self::All => c"logAll",
        }
    }

    #[must_use]
    pub const fn description(self) -> &'static str {
        match self {
            Self::Events => {
                "life cycle: instantiation, initialization, reset, termination, FMU state restored, gait changes"
            }
            Self::StatusWarning => {
                "calls that return fmi2Warning: the amplitude adjustment of eq. (8) became clamped, or a gait the co-simulated robot does not hold was chosen"
            }
            Self::StatusDiscard => "calls that return fmi2Discard (a status that is not available)",
            Self::StatusError => {
                "calls that return fmi2Error: wrong call sequence, unknown value reference, bad value with its valid range"
            }
            Self::StatusFatal => {
                "calls that return fmi2Fatal (an internal error caught at the FMI boundary)"
            }
            Self::All => "every category above, and a trace of every FMI call (verbose)",
        }
    }

    const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The category of a name, as `fmi2SetDebugLogging` receives it.
    #[must_use]
    pub fn from_name(name: &CStr) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The category in which a message of `status` is logged.
    #[must_use]
    #[allow(non_upper_case_globals)]
    pub const fn of_status(status: fmi2Status) -> Self {
        match status {
            fmi2Status_fmi2Warning => Self::StatusWarning,
            fmi2Status_fmi2Discard => Self::StatusDiscard,
            fmi2Status_fmi2Error => Self::StatusError,
            fmi2Status_fmi2Fatal => Self::StatusFatal,
            _ => Self::Events,
        }
    }
}

const EVERY_CATEGORY: u8 = (1 << Category::ALL.len()) - 1;
const ERRORS: u8 = Category::StatusError.bit() | Category::StatusFatal.bit();

/// The importer's logger, the instance name it is called with, and the
/// categories that are on.
#[derive(Debug)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: u8,
}

impl Logger {
    /// A logger with the defaults of `fmi2Instantiate` (module documentation).
    #[must_use]
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Self {
        let enabled = if logging_on { EVERY_CATEGORY } else { ERRORS };
        Self {
            callback,
            environment,
            instance_name,
            enabled,
        }
    }

    /// `fmi2SetDebugLogging(loggingOn, categories)`: the listed categories, or
    /// all when the list is empty, are set to `on`; `logAll` stands for all.
    pub fn set(&mut self, on: bool, categories: &[Category]) {
        let mask = if categories.is_empty() || categories.contains(&Category::All) {
            EVERY_CATEGORY
        } else {
            categories.iter().fold(0, |m, c| m | c.bit())
        };
        if on {
            self.enabled |= mask
        } else {
            self.enabled &= !mask
        }
    }

    /// Whether messages of `category` are passed on.
    #[must_use]
    #[inline]
    pub fn enabled(&self, category: Category) -> bool {
        self.callback.is_some() && self.enabled & category.bit() != 0
    }

    /// Logs `message()` with `status` in `category` if that category is on;
    /// the message is built only then.
    #[inline]
    pub fn log_with(
        &self,
        status: fmi2Status,
        category: Category,
        message: impl FnOnce() -> String,
    ) {
        if self.enabled(category) {
            self.emit(status, category, &message());
        }
    }

    /// Logs a message of `status` in the category of that status.
    #[inline]
    pub fn status(&self, status: fmi2Status, message: impl FnOnce() -> String) {
        self.log_with(status, Category::of_status(status), message);
    }

    /// A life-cycle message (`logEvents`, status OK).
    #[inline]
    pub fn event(&self, message: impl FnOnce() -> String) {
        self.log_with(fmi2Status_fmi2OK, Category::Events, message);
    }

    /// A trace message (`logAll`, status OK).
    #[inline]
    pub fn trace(&self, message: impl FnOnce() -> String) {
        self.log_with(fmi2Status_fmi2OK, Category::All, message);
    }

    #[cold]
    fn emit(&self, status: fmi2Status, category: Category, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        // The logger's message is a printf format: pass ours as the argument of "%s".
        let text = CString::new(message.replace('\0', "?")).unwrap_or_default();
        // SAFETY: the callback and environment come from the importer's
        // fmi2CallbackFunctions; every string is NUL-terminated and outlives the call.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.name().as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr() as *const c_char,
            );
        }
    }
}
