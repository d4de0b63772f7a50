//! Portable, versioned byte encoding of a controller (parameters, inputs, state).
//!
//! Layout, all little-endian:
//!
//! ```text
//! offset  size  field
//! 0       8     magic "QCPGSTAT"
//! 8       2     format version (u16, currently 1)
//! 10      2     reserved, 0
//! 12      4     payload length in bytes (u32)
//! 16      n     payload: f64 values (IEEE 754) and u8 values (booleans, gait), in the
//!               order written by `encode`
//! 16+n    8     FNV-1a 64 hash of bytes 0..16+n
//! ```
//!
//! It is never a memory dump: the same bytes decode on any platform, and a
//! buffer from another FMU or a damaged one is refused.

use nalgebra::Vector2;
use std::fmt;

use super::cpg::Network;
use super::params::{ConfigError, Inputs, Params};
use super::transition::MediumValue;
use super::{Gait, JOINT_COUNT, LEG_COUNT, State};

/// First bytes of every encoded controller.
pub const MAGIC: &[u8; 8] = b"QCPGSTAT";
/// The format version written by this build.
pub const VERSION: u16 = 1;
const HEADER_LEN: usize = 16;
const HASH_LEN: usize = 8;

/// Why bytes could not be decoded.
#[derive(Clone, Debug, PartialEq)]
pub enum DecodeError {
    /// Fewer bytes than the header and hash need, or than the header announces.
    Truncated { len: usize, needed: usize },
    /// Not an encoded controller of this project.
    BadMagic,
    /// A format version this build does not read.
    UnsupportedVersion(u16),
    /// The hash does not match: the bytes were damaged.
    Corrupt,
    /// The payload's length does not match its content.
    BadLength,
    /// A field holds an impossible value (e.g. a gait of 9, a boolean of 2, NaN).
    BadField(&'static str),
    /// The decoded parameters or inputs are out of range.
    Invalid(ConfigError),
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated { len, needed } => {
                write!(f, "state buffer too short: {len} bytes, {needed} needed")
            }
            Self::BadMagic => write!(f, "not a QuadrupedCpg state (bad magic bytes)"),
            Self::UnsupportedVersion(v) => write!(
                f,
                "state format version {v} is not supported (this build reads {VERSION})"
            ),
            Self::Corrupt => write!(f, "state buffer is corrupt (checksum mismatch)"),
            Self::BadLength => write!(f, "state payload length does not match its content"),
            Self::BadField(name) => write!(f, "state field `{name}` holds an invalid value"),
            Self::Invalid(e) => write!(f, "decoded state is invalid: {e}"),
        }
    }
}

impl std::error::Error for DecodeError {}

/// FNV-1a, 64 bit.
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct Writer(Vec<u8>);

impl Writer {
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|&x| self.f64(x));
    }
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], DecodeError> {
        let s = self
            .bytes
            .get(self.pos..self.pos + n)
            .ok_or(DecodeError::BadLength)?;
        self.pos += n;
        Ok(s)
    }
    fn f64(&mut self, name: &'static str) -> Result<f64, DecodeError> {
        let v = f64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes"));
        if v.is_finite() {
            Ok(v)
        } else {
            Err(DecodeError::BadField(name))
        }
    }
    fn f64s<const N: usize>(&mut self, name: &'static str) -> Result<[f64; N], DecodeError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(name)?;
        }
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }
    fn bool(&mut self, name: &'static str) -> Result<bool, DecodeError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(DecodeError::BadField(name)),
        }
    }
    fn gait(&mut self, name: &'static str) -> Result<Gait, DecodeError> {
        Gait::from_value(i64::from(self.u8()?)).map_err(|_| DecodeError::BadField(name))
    }
}

/// Encodes parameters, inputs and state (see the module documentation).
#[must_use]
pub fn encode(p: &Params, i: &Inputs, s: &State) -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(512));
    w.0.extend_from_slice(MAGIC);
    w.0.extend_from_slice(&VERSION.to_le_bytes());
    w.0.extend_from_slice(&0u16.to_le_bytes());
    w.0.extend_from_slice(&0u32.to_le_bytes()); // payload length, patched below
    // Parameters.
    w.f64s(&[
        p.mu,
        p.alpha,
        p.b,
        p.coupling_gain,
        p.tc,
        p.thigh_length_m,
        p.shank_length_m,
        p.knee_swing_rad,
    ]);
    w.bool(p.bias_compensation);
    w.bool(p.amplitude_adjustment);
    w.f64s(&[
        p.kp,
        p.kd,
        p.torque_limit_nm,
        p.max_step_s,
        p.gait_transition_time_s,
        p.amplitude_limit_rad,
        p.pitch_filter_time_s,
        p.knee_swing_exponent,
    ]);
    // Inputs.
    w.f64(i.pitch_rad);
    w.f64s(&i.joint_angle_rad);
    w.f64s(&i.joint_velocity_rad_s);
    w.f64s(&i.target_rad);
    w.f64s(&i.transition_time_s);
    w.f64s(&[i.omega_swing_rad_s, i.omega_stance_rad_s]);
    w.u8(i.gait as u8);
    w.f64(i.steer);
    // State.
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

    let payload_len = u32::try_from(w.0.len() - HEADER_LEN).expect("payload fits in u32");
    w.0[12..16].copy_from_slice(&payload_len.to_le_bytes());
    let hash = fnv1a64(&w.0);
    w.0.extend_from_slice(&hash.to_le_bytes());
    w.0
}

/// Decodes what [`encode`] wrote; ranges are checked by the caller.
pub fn decode(bytes: &[u8]) -> Result<(Params, Inputs, State), DecodeError> {
    if bytes.len() < HEADER_LEN + HASH_LEN {
        return Err(DecodeError::Truncated {
            len: bytes.len(),
            needed: HEADER_LEN + HASH_LEN,
        });
    }
    if &bytes[0..8] != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let version = u16::from_le_bytes([bytes[8], bytes[9]]);
    if version != VERSION {
        return Err(DecodeError::UnsupportedVersion(version));
    }
    let payload_len = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
    let needed = HEADER_LEN + payload_len + HASH_LEN;
    if bytes.len() < needed {
        return Err(DecodeError::Truncated {
            len: bytes.len(),
            needed,
        });
    }
    let body = &bytes[..HEADER_LEN + payload_len];
    let stored = u64::from_le_bytes(
        bytes[HEADER_LEN + payload_len..needed]
            .try_into()
            .expect("8 bytes"),
    );
    if fnv1a64(body) != stored {
        return Err(DecodeError::Corrupt);
    }
    let mut r = Reader {
        bytes: body,
        pos: HEADER_LEN,
    };
    let [
        mu,
        alpha,
        b,
        coupling_gain,
        tc,
        thigh_length_m,
        shank_length_m,
        knee_swing_rad,
    ] = r.f64s("params")?;
    let bias_compensation = r.bool("biasCompensation")?;
    let amplitude_adjustment = r.bool("amplitudeAdjustment")?;
    let [
        kp,
        kd,
        torque_limit_nm,
        max_step_s,
        gait_transition_time_s,
        amplitude_limit_rad,
        pitch_filter_time_s,
        knee_swing_exponent,
    ] = r.f64s("params")?;
    let params = Params {
        mu,
        alpha,
        b,
        coupling_gain,
        tc,
        thigh_length_m,
        shank_length_m,
        knee_swing_rad,
        bias_compensation,
        amplitude_adjustment,
        kp,
        kd,
        torque_limit_nm,
        max_step_s,
        gait_transition_time_s,
        amplitude_limit_rad,
        pitch_filter_time_s,
        knee_swing_exponent,
    };
    let pitch_rad = r.f64("pitch")?;
    let joint_angle_rad = r.f64s::<JOINT_COUNT>("angle")?;
    let joint_velocity_rad_s = r.f64s::<JOINT_COUNT>("velocity")?;
    let target_rad = r.f64s::<JOINT_COUNT>("target")?;
    let transition_time_s = r.f64s::<JOINT_COUNT>("transitionTime")?;
    let [omega_swing_rad_s, omega_stance_rad_s] = r.f64s("omega")?;
    let gait = r.gait("gait")?;
    let steer = r.f64("steer")?;
    let inputs = Inputs {
        pitch_rad,
        joint_angle_rad,
        joint_velocity_rad_s,
        target_rad,
        transition_time_s,
        omega_swing_rad_s,
        omega_stance_rad_s,
        gait,
        steer,
    };
    let time_s = r.f64("time")?;
    let mut q = [Vector2::zeros(); LEG_COUNT];
    for v in &mut q {
        let [x, z] = r.f64s("oscillator")?;
        *v = Vector2::new(x, z);
    }
    let offsets_from = r.f64s::<LEG_COUNT>("offsetsFrom")?;
    let offsets_to = r.f64s::<LEG_COUNT>("offsetsTo")?;
    let blend = r.f64("blend")?;
    if !(0.0..=1.0).contains(&blend) {
        return Err(DecodeError::BadField("blend"));
    }
    let mut medium = [MediumValue::at_rest(0.0); JOINT_COUNT];
    for m in &mut medium {
        let [y, v] = r.f64s("medium")?;
        *m = MediumValue { y, v };
    }
    let state_gait = r.gait("state.gait")?;
    let l_org_m = r.f64s::<LEG_COUNT>("lOrg")?;
    let mut amplitude_clamped = [false; LEG_COUNT];
    for c in &mut amplitude_clamped {
        *c = r.bool("amplitudeClamped")?;
    }
    let pitch_filter = r.f64s::<2>("pitchFilter")?;
    if r.pos != body.len() {
        return Err(DecodeError::BadLength);
    }
    let state = State {
        time_s,
        network: Network {
            q,
            offsets_from,
            offsets_to,
            blend,
        },
        medium,
        gait: state_gait,
        l_org_m,
        amplitude_clamped,
        pitch_filter,
    };
    Ok((params, inputs, state))
}
