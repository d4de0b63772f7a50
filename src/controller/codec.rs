//! Portable, versioned byte encoding of a controller (parameters, inputs,
//! state), in the crate's one frame ([`crate::frame`], magic "QCPGSTAT").
//!
//! Payload of version 4 (written), little-endian:
//!
//! ```text
//! parameters  u16 row count, then every value of [`PARAMS`] in table order
//!             (Real f64, Int i64, Bool and Gait u8): crate::controller::table::encode
//! inputs      the same for [`INPUTS`]
//! state       time (f64); oscillators x, z per leg; phase offsets from, to (4 f64
//!             each); blend; medium value y, v per joint; gait (u8); L_org per leg;
//!             amplitude clamped per leg (u8); the two pitch filter stages;
//!             per leg the contact feedback's held (u8), held time (f64) and
//!             loaded once (u8); the levelling weight w per leg (f64); the touch-down
//!             search's reach s per leg (f64, m)
//! ```
//!
//! Version 3 (read) is the same without the reflexes' state (read as 0: off).
//!
//! Version 2 (read) is the same without the contact feedback's state (read as
//! not held, never loaded).
//!
//! Version 1 (read) is the same without the two row counts: its tables were
//! the first [`V1_PARAM_ROWS`] and [`V1_INPUT_ROWS`] rows. Rows appended since
//! take their default value when older bytes are read, so appending a row
//! needs no new version; a buffer with more rows than this build knows is
//! refused.

use nalgebra::Vector2;
use std::f64::consts::PI;
use std::fmt;

use super::cpg::Network;
use super::feedback::Hold;
use super::params::{ConfigError, INPUTS, Inputs, PARAMS, Params};
use super::table;
use super::transition::MediumValue;
use super::{JOINT_COUNT, LEG_COUNT, State};
use crate::frame::{self, Format, FrameError, PayloadError, Reader, Version, Writer, bad};

/// The controller state format.
pub const FORMAT: Format = Format {
    magic: b"QCPGSTAT",
    name: "QuadrupedCpg controller state",
    versions: &[
        Version {
            number: 1,
            tag_len: 0,
        },
        Version {
            number: 2,
            tag_len: 0,
        },
        Version {
            number: 3,
            tag_len: 0,
        },
        Version {
            number: 4,
            tag_len: 0,
        },
    ],
};

/// Largest magnitude accepted for an oscillator state (rad) or a leg length
/// (m) when decoding: far beyond any valid state, small enough to keep the
/// arithmetic finite.
const BOUND: f64 = 100.0;

/// Rows of [`PARAMS`] in format version 1.
pub const V1_PARAM_ROWS: usize = 18;
/// Rows of [`INPUTS`] in format version 1.
pub const V1_INPUT_ROWS: usize = 9;

/// Why bytes are not an encoded controller.
#[derive(Clone, Debug, PartialEq)]
pub enum StateDecodeError {
    /// Not a frame of this format, damaged, truncated or of an unknown version.
    Frame(FrameError),
    /// The payload does not hold what the format says.
    Payload(PayloadError),
    /// The decoded parameters or inputs are out of range.
    Invalid(ConfigError),
}

impl fmt::Display for StateDecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Frame(e) => e.fmt(f),
            Self::Payload(e) => write!(f, "controller state: {e}"),
            Self::Invalid(e) => write!(f, "decoded controller state is invalid: {e}"),
        }
    }
}

impl std::error::Error for StateDecodeError {}

impl From<FrameError> for StateDecodeError {
    fn from(e: FrameError) -> Self {
        Self::Frame(e)
    }
}

impl From<PayloadError> for StateDecodeError {
    fn from(e: PayloadError) -> Self {
        Self::Payload(e)
    }
}

/// Encodes parameters, inputs and state (see the module documentation).
#[must_use]
pub fn encode(p: &Params, i: &Inputs, s: &State) -> Vec<u8> {
    let mut w = Writer::with_capacity(1024);
    table::encode(PARAMS, p, &mut w);
    table::encode(INPUTS, i, &mut w);
    encode_state(s, &mut w);
    w.seal(&FORMAT)
}

fn encode_state(s: &State, w: &mut Writer) {
    w.f64(s.time_s);
    for q in &s.network.q {
        w.f64s(&[q.x, q.y]);
    }
    w.f64s(&s.network.offsets_from);
    w.f64s(&s.network.offsets_to);
    w.f64(s.network.blend);
    for m in &s.medium {
        w.f64s(&[m.y, m.v]);
    }
    w.u8(s.gait as u8);
    w.f64s(&s.l_org_m);
    s.amplitude_clamped.iter().for_each(|&c| w.bool(c));
    w.f64s(&s.pitch_filter);
    for c in &s.contact {
        w.bool(c.held);
        w.f64(c.held_s);
        w.bool(c.loaded_once);
    }
    w.f64s(&s.levelling_weight);
    w.f64s(&s.search_m);
}

/// Decodes what [`encode`] (or version 1) wrote; ranges are checked by the caller.
pub fn decode(bytes: &[u8]) -> Result<(Params, Inputs, State), StateDecodeError> {
    let opened = frame::open(&FORMAT, bytes)?;
    let mut r = Reader::new(opened.payload);
    let mut params = Params::default();
    let mut inputs = Inputs::default();
    if opened.version == 1 {
        table::decode_values(&PARAMS[..V1_PARAM_ROWS], &mut r, &mut params)?;
        table::decode_values(&INPUTS[..V1_INPUT_ROWS], &mut r, &mut inputs)?;
    } else {
        table::decode(PARAMS, "parameters", &mut r, &mut params)?;
        table::decode(INPUTS, "inputs", &mut r, &mut inputs)?;
    }
    let state = decode_state(&mut r, opened.version)?;
    r.finish()?;
    Ok((params, inputs, state))
}

fn decode_state(r: &mut Reader, version: u16) -> Result<State, PayloadError> {
    let time_s = r.f64("time")?;
    let mut q = [Vector2::zeros(); LEG_COUNT];
    for v in &mut q {
        let [x, z] = r.f64s("oscillator")?;
        *v = Vector2::new(x, z);
    }
    if let Some(v) = q.iter().flat_map(|v| [v.x, v.y]).find(|v| v.abs() > BOUND) {
        return Err(bad("oscillator", v));
    }
    let offsets_from = r.f64s::<LEG_COUNT>("offsetsFrom")?;
    let offsets_to = r.f64s::<LEG_COUNT>("offsetsTo")?;
    // Phase offsets stay within a few turns (eqs. 4-5 with the gait blends).
    if let Some(v) = offsets_from
        .iter()
        .chain(&offsets_to)
        .find(|v| v.abs() > 8.0 * PI)
    {
        return Err(bad("phase offset", v));
    }
    let blend = r.f64("blend")?;
    if !(0.0..=1.0).contains(&blend) {
        return Err(bad("blend", blend));
    }
    let mut medium = [MediumValue::at_rest(0.0); JOINT_COUNT];
    for m in &mut medium {
        let [y, v] = r.f64s("medium")?;
        *m = MediumValue { y, v };
    }
    let g = r.u8("state.gait")?;
    let gait = super::Gait::from_value(i64::from(g)).map_err(|_| bad("state.gait", g))?;
    let l_org_m = r.f64s::<LEG_COUNT>("lOrg")?;
    if let Some(v) = l_org_m.iter().find(|l| !(**l > 0.0 && **l <= BOUND)) {
        return Err(bad("lOrg", v));
    }
    let amplitude_clamped = r.bools::<LEG_COUNT>("amplitudeClamped")?;
    let pitch_filter = r.f64s::<2>("pitchFilter")?;
    let mut contact = [Hold::default(); LEG_COUNT];
    if version >= 3 {
        for c in &mut contact {
            c.held = r.bool("held")?;
            c.held_s = r.f64("heldTime")?;
            if !(0.0..=BOUND).contains(&c.held_s) {
                return Err(bad("heldTime", c.held_s));
            }
            c.loaded_once = r.bool("loadedOnce")?;
        }
    }
    let mut levelling_weight = [0.0; LEG_COUNT];
    let mut search_m = [0.0; LEG_COUNT];
    if version >= 4 {
        levelling_weight = r.f64s("levellingWeight")?;
        if let Some(v) = levelling_weight.iter().find(|w| !(0.0..=1.0).contains(*w)) {
            return Err(bad("levellingWeight", v));
        }
        search_m = r.f64s("searchDepth")?;
        if let Some(v) = search_m.iter().find(|s| !(0.0..=BOUND).contains(*s)) {
            return Err(bad("searchDepth", v));
        }
    }
    Ok(State {
        time_s,
        network: Network {
            q,
            offsets_from,
            offsets_to,
            blend,
        },
        medium,
        gait,
        l_org_m,
        amplitude_clamped,
        pitch_filter,
        contact,
        levelling_weight,
        search_m,
    })
}
