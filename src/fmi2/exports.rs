//! The exported C functions: every function of the FMI 2.0 common and
//! co-simulation interfaces (spec chapters 2.1 and 4.2), each checked at
//! compile time against the function type of the standard's header
//! (`fmi2FunctionTypes.h`, through `fmi-sys`'s bindgen), e.g.
//! `const _: fmi2DoStepTYPE = Some(fmi2DoStep);`.
//!
//! Each body only turns C arguments into Rust ones and hands over to
//! [`Instance`]: it goes through [`with_instance`], which rejects a null or
//! foreign `fmi2Component`, checks that the call is allowed in the current
//! state (`fmi2Error` with a message naming the call and the state if not),
//! and runs the call inside `catch_unwind`, so a panic becomes `fmi2Fatal`
//! with a log message instead of unwinding into the importer. Null pointers
//! for arrays of non-zero length are errors.
//!
//! Model-exchange functions are not exported: the model description declares
//! co-simulation only.

#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;

use super::instance::{INSTANCE_MAGIC, Instance, Phase, Phases};
use super::logging::Logger;
use super::model_description::{self, MODEL_IDENTIFIER};
use super::state::{SNAPSHOT_GUARD, Snapshot};

// ---- the boundary ------------------------------------------------------------

/// The message of a caught panic.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// Runs `f` on the instance behind `c` if `call` is allowed in its phase.
///
/// # Safety
/// `c` must be null or a pointer returned by [`fmi2Instantiate`] and not yet freed.
unsafe fn with_instance(
    c: fmi2Component,
    call: &str,
    allowed: Phases,
    f: impl FnOnce(&mut Instance) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: by the contract of this function; the magic check catches some misuse.
    let Some(instance) = (unsafe { (c as *mut Instance).as_mut() }) else {
        return fmi2Status_fmi2Error;
    };
    if instance.magic != INSTANCE_MAGIC {
        return fmi2Status_fmi2Error;
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        if instance.phase == Phase::Fatal && !allowed.contains(Phase::Fatal) {
            return instance.error(
                call,
                "the instance had a fatal error: only fmi2FreeInstance is allowed",
            );
        }
        if let Err(status) = instance.check_phase(call, allowed) {
            return status;
        }
        instance.logger.trace(|| call.to_string());
        f(&mut *instance)
    }));
    match result {
        Ok(status) => status,
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            // SAFETY: the closure that borrowed the instance has ended.
            if let Some(instance) = unsafe { (c as *mut Instance).as_mut() } {
                instance.phase = Phase::Fatal;
                instance.logger.status(fmi2Status_fmi2Fatal, || {
                    format!("{call}: internal error (panic): {message}")
                });
            }
            fmi2Status_fmi2Fatal
        }
    }
}

/// `n` elements at `p`, or `None` for a null pointer with `n > 0`.
///
/// # Safety
/// A non-null `p` must point to `n` valid, initialized elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: by the contract of this function.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Like [`slice`], mutable.
///
/// # Safety
/// A non-null `p` must point to `n` valid elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: by the contract of this function.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn null_argument(instance: &Instance, call: &str, what: &str) -> fmi2Status {
    instance.error(call, format_args!("`{what}` is a null pointer"))
}

/// Runs a getter or setter on the value-reference array; `value_is_null`
/// tells whether the value array's pointer is null.
///
/// # Safety
/// As for [`with_instance`] and [`slice`].
unsafe fn values(
    c: fmi2Component,
    call: &str,
    allowed: Phases,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value_is_null: bool,
    f: impl FnOnce(&mut Instance, &[u32]) -> fmi2Status,
) -> fmi2Status {
    unsafe {
        with_instance(c, call, allowed, |inst| match slice(vr, nvr) {
            None => null_argument(inst, call, "vr"),
            Some(_) if nvr > 0 && value_is_null => null_argument(inst, call, "value"),
            Some(vrs) => f(inst, vrs),
        })
    }
}

// ---- inquire platform and version (spec 2.1.4) -------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}
const _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}
const _: fmi2GetVersionTYPE = Some(fmi2GetVersion);

// ---- creation, destruction and logging (spec 2.1.5) --------------------------

/// Creates an instance, or returns null: no callbacks, an empty instance
/// name, a type other than co-simulation or a GUID other than this build's.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer passes a valid callbacks struct or null.
        let functions = unsafe { functions.as_ref() }?;
        // SAFETY: NUL-terminated strings or null, as the standard requires.
        let name =
            (!instanceName.is_null()).then(|| unsafe { CStr::from_ptr(instanceName) }.to_owned());
        let logger_name = name
            .clone()
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| c"(unnamed)".to_owned());
        let logger = Logger::new(
            functions.logger,
            functions.componentEnvironment,
            logger_name,
            loggingOn != 0,
        );
        let instance = Instance::new(logger);
        const CALL: &str = "fmi2Instantiate";
        if name.as_ref().is_none_or(|n| n.is_empty()) {
            instance.error(CALL, "instanceName must be a non-empty string");
            return None;
        }
        if fmuType != fmi2Type_fmi2CoSimulation {
            instance.error(CALL, format_args!("fmuType = {fmuType}: {MODEL_IDENTIFIER} supports co-simulation (fmi2CoSimulation = 1) only"));
            return None;
        }
        // SAFETY: as above.
        let guid = if fmuGUID.is_null() {
            "(null)".into()
        } else {
            unsafe { CStr::from_ptr(fmuGUID) }.to_string_lossy()
        };
        if guid != model_description::guid() {
            instance.error(
                CALL,
                format_args!(
                    "fmuGUID {guid} is not this binary's {}: the modelDescription.xml does not belong to it",
                    model_description::guid()
                ),
            );
            return None;
        }
        instance.logger.event(|| {
            format!(
                "{CALL}: {MODEL_IDENTIFIER} {} instantiated",
                env!("CARGO_PKG_VERSION")
            )
        });
        Some(Box::into_raw(Box::new(instance)) as fmi2Component)
    }));
    result.ok().flatten().unwrap_or(std::ptr::null_mut())
}
const _: fmi2InstantiateTYPE = Some(fmi2Instantiate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: `c` is null or from fmi2Instantiate.
    let alive = unsafe { with_instance(c, "fmi2FreeInstance", Phases::ANY, |_| fmi2Status_fmi2OK) };
    if alive == fmi2Status_fmi2OK {
        // SAFETY: a live instance made by Box::into_raw; the magic is cleared
        // so that a second free is refused.
        let mut instance = unsafe { Box::from_raw(c as *mut Instance) };
        instance.magic = 0;
        let _ = catch_unwind(AssertUnwindSafe(move || {
            instance.logger.event(|| "fmi2FreeInstance".to_owned());
            drop(instance);
        }));
    }
}
const _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const CALL: &str = "fmi2SetDebugLogging";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| {
            let Some(pointers) = slice(categories, nCategories) else {
                return null_argument(inst, CALL, "categories");
            };
            if pointers.iter().any(|p| p.is_null()) {
                return null_argument(inst, CALL, "categories[i]");
            }
            let names: Vec<&CStr> = pointers.iter().map(|p| CStr::from_ptr(*p)).collect();
            inst.set_debug_logging(loggingOn != 0, &names)
        })
    }
}
const _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);

// ---- initialization, termination, reset (spec 2.1.6) ---------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetupExperiment", Phases::INSTANTIATED, |inst| {
            inst.setup_experiment(
                (toleranceDefined != 0).then_some(tolerance),
                startTime,
                (stopTimeDefined != 0).then_some(stopTime),
            )
        })
    }
}
const _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(
            c,
            "fmi2EnterInitializationMode",
            Phases::INSTANTIATED,
            Instance::enter_initialization_mode,
        )
    }
}
const _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(
            c,
            "fmi2ExitInitializationMode",
            Phases::INITIALIZATION,
            Instance::exit_initialization_mode,
        )
    }
}
const _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(
            c,
            "fmi2Terminate",
            Phases::STEP_COMPLETE,
            Instance::terminate,
        )
    }
}
const _: fmi2TerminateTYPE = Some(fmi2Terminate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2Reset", Phases::ALIVE, Instance::reset) }
}
const _: fmi2ResetTYPE = Some(fmi2Reset);

// ---- getting and setting values (spec 2.1.7) -----------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2GetReal",
            Phases::GETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| {
                let out = slice_mut(value, nvr).unwrap_or_default();
                inst.get_real(vrs, out)
            },
        )
    }
}
const _: fmi2GetRealTYPE = Some(fmi2GetReal);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2GetInteger",
            Phases::GETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| {
                let out = slice_mut(value, nvr).unwrap_or_default();
                inst.get_integer(vrs, out)
            },
        )
    }
}
const _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2GetBoolean",
            Phases::GETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| {
                let out = slice_mut(value, nvr).unwrap_or_default();
                inst.get_boolean(vrs, out)
            },
        )
    }
}
const _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2GetString",
            Phases::GETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| inst.no_strings("fmi2GetString", vrs),
        )
    }
}
const _: fmi2GetStringTYPE = Some(fmi2GetString);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2SetReal",
            Phases::SETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| {
                let v = slice(value, nvr).unwrap_or_default();
                inst.set_real(vrs, v)
            },
        )
    }
}
const _: fmi2SetRealTYPE = Some(fmi2SetReal);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2SetInteger",
            Phases::SETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| {
                let v = slice(value, nvr).unwrap_or_default();
                inst.set_integer(vrs, v)
            },
        )
    }
}
const _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2SetBoolean",
            Phases::SETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| {
                let v = slice(value, nvr).unwrap_or_default();
                inst.set_boolean(vrs, v)
            },
        )
    }
}
const _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        values(
            c,
            "fmi2SetString",
            Phases::SETTABLE,
            vr,
            nvr,
            value.is_null(),
            |inst, vrs| inst.no_strings("fmi2SetString", vrs),
        )
    }
}
const _: fmi2SetStringTYPE = Some(fmi2SetString);

// ---- FMU states (spec 2.1.8) ---------------------------------------------------

/// The snapshot behind an `fmi2FMUstate`, if it is one of ours.
///
/// # Safety
/// `s` must be null or a state made by this FMU and not yet freed.
unsafe fn snapshot<'a>(s: fmi2FMUstate) -> Option<&'a mut Snapshot> {
    // SAFETY: by the contract of this function; the magic check catches some misuse.
    unsafe { (s as *mut Snapshot).as_mut() }.filter(|s| s.guard == SNAPSHOT_GUARD)
}

/// Stores `new` in `*slot`: into the snapshot already there, or a new one.
///
/// # Safety
/// `*slot` must be null or a state made by this FMU and not yet freed.
unsafe fn store(slot: &mut fmi2FMUstate, new: Snapshot) -> bool {
    if slot.is_null() {
        *slot = Box::into_raw(Box::new(new)) as fmi2FMUstate;
        true
    } else if let Some(existing) = unsafe { snapshot(*slot) } {
        *existing = new;
        true
    } else {
        false
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const CALL: &str = "fmi2GetFMUstate";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| {
            let Some(slot) = FMUstate.as_mut() else {
                return null_argument(inst, CALL, "FMUstate");
            };
            if store(slot, Snapshot::of(inst)) {
                fmi2Status_fmi2OK
            } else {
                inst.error(
                    CALL,
                    "*FMUstate is neither null nor an FMU state of this FMU",
                )
            }
        })
    }
}
const _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    const CALL: &str = "fmi2SetFMUstate";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| match snapshot(FMUstate) {
            Some(s) => {
                s.restore(inst);
                inst.logger
                    .event(|| format!("{CALL}: FMU state of t = {} s restored", s.time()));
                fmi2Status_fmi2OK
            }
            None => inst.error(CALL, "FMUstate is null or not an FMU state of this FMU"),
        })
    }
}
const _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const CALL: &str = "fmi2FreeFMUstate";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| {
            let Some(slot) = FMUstate.as_mut() else {
                return null_argument(inst, CALL, "FMUstate");
            };
            if slot.is_null() {
                return fmi2Status_fmi2OK;
            }
            match snapshot(*slot) {
                Some(s) => {
                    s.guard = 0;
                    drop(Box::from_raw(*slot as *mut Snapshot));
                    *slot = std::ptr::null_mut();
                    fmi2Status_fmi2OK
                }
                None => inst.error(CALL, "*FMUstate is not an FMU state of this FMU"),
            }
        })
    }
}
const _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const CALL: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| {
            let Some(size) = size.as_mut() else {
                return null_argument(inst, CALL, "size");
            };
            match snapshot(FMUstate) {
                Some(s) => {
                    *size = s.serialize().len();
                    fmi2Status_fmi2OK
                }
                None => inst.error(CALL, "FMUstate is null or not an FMU state of this FMU"),
            }
        })
    }
}
const _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const CALL: &str = "fmi2SerializeFMUstate";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| {
            let Some(s) = snapshot(FMUstate) else {
                return inst.error(CALL, "FMUstate is null or not an FMU state of this FMU");
            };
            let bytes = s.serialize();
            if size < bytes.len() {
                return inst.error(CALL, format_args!("size = {size} bytes is too small: the state needs {} (fmi2SerializedFMUstateSize)", bytes.len()));
            }
            let Some(out) = slice_mut(serializedState as *mut u8, bytes.len()) else {
                return null_argument(inst, CALL, "serializedState");
            };
            out.copy_from_slice(&bytes);
            fmi2Status_fmi2OK
        })
    }
}
const _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const CALL: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        with_instance(c, CALL, Phases::ALIVE, |inst| {
            let Some(bytes) = slice(serializedState as *const u8, size) else {
                return null_argument(inst, CALL, "serializedState");
            };
            let Some(slot) = FMUstate.as_mut() else {
                return null_argument(inst, CALL, "FMUstate");
            };
            match Snapshot::deserialize(bytes) {
                Ok(s) => {
                    if store(slot, s) {
                        fmi2Status_fmi2OK
                    } else {
                        inst.error(
                            CALL,
                            "*FMUstate is neither null nor an FMU state of this FMU",
                        )
                    }
                }
                Err(e) => inst.error(CALL, format_args!("{e}; nothing was changed")),
            }
        })
    }
}
const _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    const CALL: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        with_instance(c, CALL, Phases::ANY, |inst| {
            inst.unsupported(CALL, "providesDirectionalDerivative=\"false\"")
        })
    }
}
const _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);

// ---- co-simulation (spec 4.2) ----------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    const CALL: &str = "fmi2SetRealInputDerivatives";
    unsafe {
        with_instance(c, CALL, Phases::ANY, |inst| {
            inst.unsupported(CALL, "canInterpolateInputs=\"false\"")
        })
    }
}
const _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const CALL: &str = "fmi2GetRealOutputDerivatives";
    unsafe {
        with_instance(c, CALL, Phases::ANY, |inst| {
            inst.unsupported(CALL, "maxOutputDerivativeOrder=\"0\"")
        })
    }
}
const _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2DoStep", Phases::STEP_COMPLETE, |inst| {
            inst.do_step(currentCommunicationPoint, communicationStepSize)
        })
    }
}
const _: fmi2DoStepTYPE = Some(fmi2DoStep);

/// `fmi2DoStep` never returns `fmi2Pending`, so there is no step to cancel.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    const CALL: &str = "fmi2CancelStep";
    unsafe {
        with_instance(c, CALL, Phases::ANY, |inst| {
            inst.error(
                CALL,
                "no step is in progress: fmi2DoStep is synchronous and never returns fmi2Pending",
            )
        })
    }
}
const _: fmi2CancelStepTYPE = Some(fmi2CancelStep);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    const CALL: &str = "fmi2GetStatus";
    unsafe {
        with_instance(c, CALL, Phases::AFTER_INIT, |inst| match value.as_mut() {
            None => null_argument(inst, CALL, "value"),
            Some(_) => inst.status_not_available(CALL, s),
        })
    }
}
const _: fmi2GetStatusTYPE = Some(fmi2GetStatus);

/// `fmi2LastSuccessfulTime`: the FMU's time.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const CALL: &str = "fmi2GetRealStatus";
    unsafe {
        with_instance(c, CALL, Phases::AFTER_INIT, |inst| match value.as_mut() {
            None => null_argument(inst, CALL, "value"),
            Some(v) if s == fmi2StatusKind_fmi2LastSuccessfulTime => {
                *v = inst.last_successful_time();
                fmi2Status_fmi2OK
            }
            Some(_) => inst.status_not_available(CALL, s),
        })
    }
}
const _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    const CALL: &str = "fmi2GetIntegerStatus";
    unsafe {
        with_instance(c, CALL, Phases::AFTER_INIT, |inst| match value.as_mut() {
            None => null_argument(inst, CALL, "value"),
            Some(_) => inst.status_not_available(CALL, s),
        })
    }
}
const _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);

/// `fmi2Terminated`: always false (the FMU never asks to stop the simulation).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const CALL: &str = "fmi2GetBooleanStatus";
    unsafe {
        with_instance(c, CALL, Phases::AFTER_INIT, |inst| match value.as_mut() {
            None => null_argument(inst, CALL, "value"),
            Some(v) if s == fmi2StatusKind_fmi2Terminated => {
                *v = fmi2False as fmi2Boolean;
                fmi2Status_fmi2OK
            }
            Some(_) => inst.status_not_available(CALL, s),
        })
    }
}
const _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    const CALL: &str = "fmi2GetStringStatus";
    unsafe {
        with_instance(c, CALL, Phases::AFTER_INIT, |inst| match value.as_mut() {
            None => null_argument(inst, CALL, "value"),
            Some(_) => inst.status_not_available(CALL, s),
        })
    }
}
const _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    /// An instance without a logger, in Step Complete, as the C side sees it.
    fn component() -> fmi2Component {
        let logger = Logger::new(
            None,
            std::ptr::null_mut(),
            CString::new("t").unwrap(),
            false,
        );
        let mut instance = Instance::new(logger);
        assert_eq!(instance.enter_initialization_mode(), fmi2Status_fmi2OK);
        assert_eq!(instance.exit_initialization_mode(), fmi2Status_fmi2OK);
        Box::into_raw(Box::new(instance)) as fmi2Component
    }

    #[test]
    fn a_panic_becomes_fatal_and_only_free_instance_is_left() {
        let c = component();
        let status = unsafe { with_instance(c, "test", Phases::ALIVE, |_| panic!("boom")) };
        assert_eq!(status, fmi2Status_fmi2Fatal);
        assert_eq!(unsafe { fmi2DoStep(c, 0.0, 1e-3, 1) }, fmi2Status_fmi2Error);
        unsafe { fmi2FreeInstance(c) };
    }

    #[test]
    fn null_and_foreign_pointers_are_errors() {
        let vr = [1u32];
        let mut value = [0.0];
        assert_eq!(
            unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1) },
            fmi2Status_fmi2Error
        );
        let mut not_an_instance = [0u64; 64];
        assert_eq!(
            unsafe { fmi2Terminate(not_an_instance.as_mut_ptr().cast()) },
            fmi2Status_fmi2Error
        );
        let c = component();
        assert_eq!(
            unsafe { fmi2GetReal(c, std::ptr::null(), 1, value.as_mut_ptr()) },
            fmi2Status_fmi2Error
        );
        assert_eq!(
            unsafe { fmi2GetReal(c, vr.as_ptr(), 1, std::ptr::null_mut()) },
            fmi2Status_fmi2Error
        );
        assert_eq!(
            unsafe { fmi2GetReal(c, std::ptr::null(), 0, std::ptr::null_mut()) },
            fmi2Status_fmi2OK
        );
        assert_eq!(
            unsafe { fmi2GetReal(c, vr.as_ptr(), 1, value.as_mut_ptr()) },
            fmi2Status_fmi2OK
        );
        assert_eq!(
            unsafe { fmi2SetFMUstate(c, std::ptr::null_mut()) },
            fmi2Status_fmi2Error
        );
        assert_eq!(
            unsafe { fmi2SetFMUstate(c, not_an_instance.as_mut_ptr().cast()) },
            fmi2Status_fmi2Error
        );
        assert_eq!(
            unsafe { fmi2GetFMUstate(c, std::ptr::null_mut()) },
            fmi2Status_fmi2Error
        );
        unsafe { fmi2FreeInstance(c) };
        assert!(
            unsafe {
                fmi2Instantiate(
                    c"x".as_ptr(),
                    1,
                    c"g".as_ptr(),
                    std::ptr::null(),
                    std::ptr::null(),
                    0,
                    0,
                )
            }
            .is_null()
        );
    }
}
