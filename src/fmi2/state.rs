//! FMU states (FMI 2.0 spec 2.1.8): `fmi2GetFMUstate` takes a [`Snapshot`]
//! of an instance, `fmi2SetFMUstate` puts one back (in the same or another
//! instance of this FMU), and `fmi2SerializeFMUstate` /
//! `fmi2DeSerializeFMUstate` turn it into portable bytes and back.
//!
//! The bytes are never a memory dump. Layout, little-endian:
//!
//! ```text
//! offset  size  field
//! 0       8     magic "QCPGFMU2"
//! 8       2     format version (u16, currently 1)
//! 10      2     reserved, 0
//! 12      8     model fingerprint: FNV-1a 64 of the model description's GUID
//! 20      4     payload length n (u32)
//! 24      n     payload: FMI state machine phase (u8), startTime (f64),
//!               stopTime defined (u8) and stopTime (f64), FMU time (f64),
//!               then the model (super::model::Model::encode: every parameter
//!               and input as set, then the controller in its own versioned
//!               format, crate::controller::codec)
//! 24+n    8     FNV-1a 64 of bytes 0..24+n
//! ```
//!
//! A truncated, damaged, foreign (other magic or fingerprint) or newer buffer,
//! and any value outside its range, is rejected with a message that says why.

use crate::controller::codec::fnv1a64;

use super::instance::{Instance, Phase};
use super::model::Model;
use super::model_description;

const MAGIC: &[u8; 8] = b"QCPGFMU2";
const VERSION: u16 = 1;
const HEADER_LEN: usize = 24;
const HASH_LEN: usize = 8;

/// Guard value in every live [`Snapshot`].
pub const SNAPSHOT_MAGIC: u64 = 0x5143_5047_5354_4154; // "QCPGSTAT"

/// Everything an instance is, but its logger.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub magic: u64,
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    model: Model,
}

impl Snapshot {
    /// The state of `instance` (never in phase Fatal: that is refused earlier).
    #[must_use]
    pub fn of(instance: &Instance) -> Self {
        Self {
            magic: SNAPSHOT_MAGIC,
            phase: instance.phase,
            start_time: instance.start_time,
            stop_time: instance.stop_time,
            time: instance.time,
            model: instance.model.clone(),
        }
    }

    /// Puts this state into `instance`.
    pub fn restore(&self, instance: &mut Instance) {
        instance.phase = self.phase;
        instance.start_time = self.start_time;
        instance.stop_time = self.stop_time;
        instance.time = self.time;
        instance.model = self.model.clone();
    }

    /// The FMU time of this state, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The portable bytes of the module documentation.
    #[must_use]
    pub fn serialize(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(1024);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&fingerprint().to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes()); // payload length, patched below
        out.push(self.phase.code());
        out.extend_from_slice(&self.start_time.to_le_bytes());
        out.push(u8::from(self.stop_time.is_some()));
        out.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        out.extend_from_slice(&self.time.to_le_bytes());
        self.model.encode(&mut out);
        let payload = u32::try_from(out.len() - HEADER_LEN).unwrap_or(u32::MAX);
        out[20..24].copy_from_slice(&payload.to_le_bytes());
        let hash = fnv1a64(&out);
        out.extend_from_slice(&hash.to_le_bytes());
        out
    }

    /// Reads bytes written by [`Snapshot::serialize`] (by this FMU, on any platform).
    pub fn deserialize(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < HEADER_LEN + HASH_LEN {
            return Err(format!(
                "{} bytes is too short for an FMU state (at least {})",
                bytes.len(),
                HEADER_LEN + HASH_LEN
            ));
        }
        if &bytes[0..8] != MAGIC {
            return Err("not a QuadrupedCpg FMU state (bad magic bytes)".to_owned());
        }
        let u16_at = |i: usize| u16::from_le_bytes([bytes[i], bytes[i + 1]]);
        let version = u16_at(8);
        if version != VERSION {
            return Err(format!(
                "FMU state format version {version} is not supported (this FMU reads {VERSION})"
            ));
        }
        let mut word = [0u8; 8];
        word.copy_from_slice(&bytes[12..20]);
        if u64::from_le_bytes(word) != fingerprint() {
            return Err(
                "the FMU state was saved by another FMU (its model description GUID differs)"
                    .to_owned(),
            );
        }
        let payload = u32::from_le_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]) as usize;
        let end = HEADER_LEN
            .checked_add(payload)
            .filter(|e| e + HASH_LEN == bytes.len());
        let Some(end) = end else {
            return Err(format!(
                "FMU state length {} does not match its header ({payload} payload bytes)",
                bytes.len()
            ));
        };
        word.copy_from_slice(&bytes[end..end + HASH_LEN]);
        if fnv1a64(&bytes[..end]) != u64::from_le_bytes(word) {
            return Err("the FMU state is corrupt (checksum mismatch)".to_owned());
        }
        let body = &bytes[HEADER_LEN..end];
        let f64_at = |i: usize| -> Result<f64, String> {
            let s = body.get(i..i + 8).ok_or("the FMU state is truncated")?;
            let mut w = [0u8; 8];
            w.copy_from_slice(s);
            let v = f64::from_le_bytes(w);
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("the FMU state holds a non-finite time {v}"))
            }
        };
        let phase = body
            .first()
            .and_then(|&c| Phase::from_code(c))
            .ok_or("the FMU state holds an invalid phase")?;
        let start_time = f64_at(1)?;
        let stop_defined = *body.get(9).ok_or("the FMU state is truncated")?;
        let stop = f64_at(10)?;
        let time = f64_at(18)?;
        let stop_time = match stop_defined {
            0 => None,
            1 => Some(stop),
            b => {
                return Err(format!(
                    "the FMU state's stopTime flag holds {b}, not 0 or 1"
                ));
            }
        };
        let (model, used) = Model::decode(&body[26..])?;
        if 26 + used != body.len() {
            return Err("the FMU state has trailing bytes".to_owned());
        }
        let stepping = matches!(phase, Phase::StepComplete | Phase::Terminated);
        if model.initialized() != stepping {
            return Err(format!(
                "the FMU state is inconsistent: state {phase} with{} a controller",
                if model.initialized() { "" } else { "out" }
            ));
        }
        Ok(Self {
            magic: SNAPSHOT_MAGIC,
            phase,
            start_time,
            stop_time,
            time,
            model,
        })
    }
}

/// Identifies the model description (and so the variable table) of this build.
fn fingerprint() -> u64 {
    fnv1a64(model_description::guid().as_bytes())
}
