//! Shared by the integration tests: the exported FMI 2.0 functions of the
//! library, called in-process (the same symbols the FMU's `.so` exports),
//! and a small owner of one instance.
#![allow(dead_code, non_snake_case, unused_imports)]

use std::ffi::{CString, c_char, c_void};

pub use fmi_sys::fmi2::{
    fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Real, fmi2Status,
    fmi2Status_fmi2Error, fmi2Status_fmi2Fatal, fmi2Status_fmi2OK, fmi2Status_fmi2Warning,
    fmi2Type_fmi2CoSimulation,
};

unsafe extern "C" {
    pub fn fmi2Instantiate(
        instanceName: *const c_char,
        fmuType: u32,
        fmuGUID: *const c_char,
        fmuResourceLocation: *const c_char,
        functions: *const fmi2CallbackFunctions,
        visible: fmi2Boolean,
        loggingOn: fmi2Boolean,
    ) -> fmi2Component;
    pub fn fmi2FreeInstance(c: fmi2Component);
    pub fn fmi2SetupExperiment(
        c: fmi2Component,
        toleranceDefined: fmi2Boolean,
        tolerance: f64,
        startTime: f64,
        stopTimeDefined: fmi2Boolean,
        stopTime: f64,
    ) -> fmi2Status;
    pub fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status;
    pub fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status;
    pub fn fmi2Terminate(c: fmi2Component) -> fmi2Status;
    pub fn fmi2Reset(c: fmi2Component) -> fmi2Status;
    pub fn fmi2GetReal(c: fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> fmi2Status;
    pub fn fmi2GetInteger(c: fmi2Component, vr: *const u32, n: usize, v: *mut i32) -> fmi2Status;
    pub fn fmi2GetBoolean(c: fmi2Component, vr: *const u32, n: usize, v: *mut i32) -> fmi2Status;
    pub fn fmi2SetReal(c: fmi2Component, vr: *const u32, n: usize, v: *const f64) -> fmi2Status;
    pub fn fmi2SetInteger(c: fmi2Component, vr: *const u32, n: usize, v: *const i32) -> fmi2Status;
    pub fn fmi2SetBoolean(c: fmi2Component, vr: *const u32, n: usize, v: *const i32) -> fmi2Status;
    pub fn fmi2DoStep(c: fmi2Component, t: f64, h: f64, noSetPrior: fmi2Boolean) -> fmi2Status;
    pub fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
    pub fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status;
    pub fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
    pub fn fmi2SerializedFMUstateSize(
        c: fmi2Component,
        s: fmi2FMUstate,
        size: *mut usize,
    ) -> fmi2Status;
    pub fn fmi2SerializeFMUstate(
        c: fmi2Component,
        s: fmi2FMUstate,
        bytes: *mut c_char,
        size: usize,
    ) -> fmi2Status;
    pub fn fmi2DeSerializeFMUstate(
        c: fmi2Component,
        bytes: *const c_char,
        size: usize,
        s: *mut fmi2FMUstate,
    ) -> fmi2Status;
}

/// The GUID of the committed modelDescription.xml (the one this build checks).
#[must_use]
pub fn guid() -> CString {
    let xml = include_str!("../../modelDescription.xml");
    let start = xml.find("guid=\"").expect("guid attribute") + 6;
    let end = start + xml[start..].find('"').expect("end of guid");
    CString::new(&xml[start..end]).expect("no NUL")
}

/// Value reference of a variable of the committed modelDescription.xml.
#[must_use]
pub fn vr(name: &str) -> u32 {
    let xml = include_str!("../../modelDescription.xml");
    let key = format!("name=\"{name}\" valueReference=\"");
    let start = xml
        .find(&key)
        .unwrap_or_else(|| panic!("no variable {name}"))
        + key.len();
    let end = start + xml[start..].find('"').expect("end of value reference");
    xml[start..end].parse().expect("a number")
}

unsafe extern "C" fn no_alloc(_n: usize, _size: usize) -> *mut c_void {
    std::ptr::null_mut()
}
unsafe extern "C" fn no_free(_p: *mut c_void) {}

/// Callbacks without a logger (messages are dropped).
#[must_use]
pub fn callbacks() -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: None,
        allocateMemory: Some(no_alloc),
        freeMemory: Some(no_free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    })
}

/// One instance, freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Fmu {
    #[must_use]
    pub fn instantiate(name: &str) -> Self {
        let callbacks = callbacks();
        let name = CString::new(name).unwrap();
        let guid = guid();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate returned null");
        Self {
            c,
            _callbacks: callbacks,
        }
    }

    pub fn set_real(&self, vrs: &[u32], v: &[f64]) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }
    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![0.0; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn set_integer(&self, vrs: &[u32], v: &[i32]) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }
    pub fn set_boolean(&self, vrs: &[u32], v: &[i32]) -> fmi2Status {
        unsafe { fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }
    pub fn setup(&self) -> fmi2Status {
        unsafe { fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }
    pub fn enter(&self) -> fmi2Status {
        unsafe { fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&self) -> fmi2Status {
        unsafe { fmi2ExitInitializationMode(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, 0) }
    }

    /// The current state, serialized.
    #[must_use]
    pub fn serialize(&self) -> Vec<u8> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi2GetFMUstate(self.c, &mut s) },
            fmi2Status_fmi2OK
        );
        let mut size = 0;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut size) },
            fmi2Status_fmi2OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr().cast(), size) },
            fmi2Status_fmi2OK
        );
        assert_eq!(
            unsafe { fmi2FreeFMUstate(self.c, &mut s) },
            fmi2Status_fmi2OK
        );
        bytes
    }

    /// Deserializes `bytes` and sets the state; the status of the first failing call.
    pub fn restore(&self, bytes: &[u8]) -> fmi2Status {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let status =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        if status != fmi2Status_fmi2OK {
            return status;
        }
        let status = unsafe { fmi2SetFMUstate(self.c, s) };
        assert_eq!(
            unsafe { fmi2FreeFMUstate(self.c, &mut s) },
            fmi2Status_fmi2OK
        );
        status
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

#[must_use]
pub fn to_hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 2 + bytes.len() / 32 + 1);
    for (i, b) in bytes.iter().enumerate() {
        s.push_str(&format!("{b:02x}"));
        if i % 32 == 31 {
            s.push('\n');
        }
    }
    s.push('\n');
    s
}

#[must_use]
pub fn from_hex(text: &str) -> Vec<u8> {
    let digits: Vec<u8> = text.bytes().filter(u8::is_ascii_hexdigit).collect();
    digits
        .chunks(2)
        .map(|p| u8::from_str_radix(std::str::from_utf8(p).unwrap(), 16).unwrap())
        .collect()
}

/// Every variable of the committed modelDescription.xml: (name, value
/// reference, FMI type element, causality).
#[must_use]
pub fn variables() -> Vec<(String, u32, String, String)> {
    let xml = include_str!("../../modelDescription.xml");
    let attr = |line: &str, key: &str| -> Option<String> {
        let k = format!("{key}=\"");
        let s = line.find(&k)? + k.len();
        let e = s + line[s..].find('"')?;
        Some(line[s..e].to_owned())
    };
    let lines: Vec<&str> = xml.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.contains("<ScalarVariable ") {
            let ty = lines[i + 1].trim().trim_start_matches('<');
            let ty = ty.split([' ', '/']).next().unwrap_or("").to_owned();
            out.push((
                attr(line, "name").unwrap(),
                attr(line, "valueReference").unwrap().parse().unwrap(),
                ty,
                attr(line, "causality").unwrap(),
            ));
        }
    }
    out
}
