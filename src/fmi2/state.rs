//! FMU states (FMI 2.0 spec 2.1.8): `fmi2GetFMUstate` takes a [`Snapshot`]
//! of an instance, `fmi2SetFMUstate` puts one back (in the same or another
//! instance of this FMU), and `fmi2SerializeFMUstate` /
//! `fmi2DeSerializeFMUstate` turn it into portable bytes and back.
//!
//! The bytes are the crate's one frame ([`crate::frame`], magic "QCPGFMU2").
//! Payload, little-endian:
//!
//! ```text
//! phase          FMI state machine phase (u8)
//! startTime      f64
//! stopTime       defined (u8), value (f64)
//! time           the FMU's time (f64)
//! model          super::model::Model::encode: every parameter and input as set
//!                (the controller's tables, with row counts), then the
//!                controller in its own versioned format as a block
//! ```
//!
//! Version 2 is written. Version 1 (read) carried an 8-byte header tag, the
//! FNV-1a 64 of the model description's GUID, and tables without row counts;
//! only the states of the last version-1 build ([`V1_FINGERPRINT`]) are read,
//! since earlier builds laid their tables out differently. A truncated,
//! damaged, foreign or newer buffer, and any value outside its range, is
//! refused with a [`SnapshotError`] that says why.

use std::fmt;

use crate::controller::{ConfigError, StateDecodeError};
use crate::frame::{self, Format, FrameError, PayloadError, Reader, Version, Writer};

use super::instance::{Instance, Phase};
use super::model::Model;

/// The FMU state format.
pub const FORMAT: Format = Format {
    magic: b"QCPGFMU2",
    name: "QuadrupedCpg FMU state",
    versions: &[
        Version {
            number: 1,
            tag_len: 8,
        },
        Version {
            number: 2,
            tag_len: 0,
        },
    ],
};

/// The tag of version-1 states of the last build that wrote them: FNV-1a 64
/// of its GUID {c2b3e1a0-...} (as in `tests/data/fmu_state_v1.hex`).
pub const V1_FINGERPRINT: u64 = 0x3ae6_65d3_e90e_76ef;

/// Guard value in every live [`Snapshot`] ("QCPGSNAP"), against a stale or
/// foreign `fmi2FMUstate` pointer.
pub const SNAPSHOT_GUARD: u64 = 0x5143_5047_534e_4150;

/// Why bytes are not an FMU state of this FMU.
#[derive(Clone, Debug, PartialEq)]
pub enum SnapshotError {
    /// Not a frame of this format, damaged, truncated or of an unknown version.
    Frame(FrameError),
    /// The payload does not hold what the format says.
    Payload(PayloadError),
    /// A version-1 state of another build (its GUID fingerprint differs).
    OtherBuild { fingerprint: u64 },
    /// The controller inside is refused.
    Controller(StateDecodeError),
    /// A parameter or input as set is out of its range.
    Invalid(ConfigError),
    /// The phase does not fit the presence of a controller.
    Inconsistent { phase: Phase, initialized: bool },
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Frame(e) => e.fmt(f),
            Self::Payload(e) => write!(f, "FMU state: {e}"),
            Self::OtherBuild { fingerprint } => write!(
                f,
                "the version-1 FMU state was saved by another build of this FMU (GUID fingerprint {fingerprint:#018x}): its layout is unknown"
            ),
            Self::Controller(e) => write!(f, "the FMU state's controller is refused: {e}"),
            Self::Invalid(e) => write!(f, "the FMU state holds an invalid value: {e}"),
            Self::Inconsistent { phase, initialized } => write!(
                f,
                "the FMU state is inconsistent: state {phase} with{} a controller",
                if *initialized { "" } else { "out" }
            ),
        }
    }
}

impl std::error::Error for SnapshotError {}

impl From<FrameError> for SnapshotError {
    fn from(e: FrameError) -> Self {
        Self::Frame(e)
    }
}

impl From<PayloadError> for SnapshotError {
    fn from(e: PayloadError) -> Self {
        Self::Payload(e)
    }
}

impl From<StateDecodeError> for SnapshotError {
    fn from(e: StateDecodeError) -> Self {
        Self::Controller(e)
    }
}

/// Everything an instance is, but its logger.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub guard: u64,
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
            guard: SNAPSHOT_GUARD,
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
        let mut w = Writer::with_capacity(1536);
        w.u8(self.phase.code());
        w.f64(self.start_time);
        w.bool(self.stop_time.is_some());
        w.f64(self.stop_time.unwrap_or(0.0));
        w.f64(self.time);
        self.model.encode(&mut w);
        w.seal(&FORMAT)
    }

    /// Reads bytes written by [`Snapshot::serialize`] (by this FMU, on any
    /// platform), or version 1 of the last build that wrote it.
    pub fn deserialize(bytes: &[u8]) -> Result<Self, SnapshotError> {
        let opened = frame::open(&FORMAT, bytes)?;
        if opened.version == 1 {
            let mut tag = [0u8; 8];
            tag.copy_from_slice(opened.tag);
            let fingerprint = u64::from_le_bytes(tag);
            if fingerprint != V1_FINGERPRINT {
                return Err(SnapshotError::OtherBuild { fingerprint });
            }
        }
        let mut r = Reader::new(opened.payload);
        let code = r.u8("phase")?;
        let phase = Phase::from_code(code).ok_or_else(|| frame::bad("phase", code))?;
        let start_time = r.f64("startTime")?;
        let stop_defined = r.bool("stopTime defined")?;
        let stop = r.f64("stopTime")?;
        let time = r.f64("time")?;
        let model = Model::decode(&mut r, opened.version)?;
        r.finish()?;
        let stepping = matches!(phase, Phase::StepComplete | Phase::Terminated);
        if model.initialized() != stepping {
            return Err(SnapshotError::Inconsistent {
                phase,
                initialized: model.initialized(),
            });
        }
        Ok(Self {
            guard: SNAPSHOT_GUARD,
            phase,
            start_time,
            stop_time: stop_defined.then_some(stop),
            time,
            model,
        })
    }
}
