//! The one byte frame of every format this crate writes: the controller's
//! state ([`crate::controller::codec`]), and the FMU's states (`fmi2::state`,
//! whose model section is written by the same [`Writer`] and read by the
//! same [`Reader`]).
//!
//! Layout, all little-endian:
//!
//! ```text
//! offset   size  field
//! 0        8     magic (names the format)
//! 8        2     format version (u16)
//! 10       2     reserved, 0
//! 12       t     tag: t bytes whose length the format fixes per version (0 for
//!                every current version; 8 in version 1 of the FMU state)
//! 12+t     4     payload length n (u32)
//! 16+t     n     payload
//! 16+t+n   8     FNV-1a 64 of bytes 0..16+t+n
//! ```
//!
//! It is never a memory dump: the same bytes decode on any platform, and a
//! damaged, truncated, foreign or newer buffer is refused with a
//! [`FrameError`] that says which; a payload that does not hold what its
//! format says is refused with a [`PayloadError`].

use std::fmt;

/// FNV-1a, 64 bit: the frame's checksum, and the hash behind the FMU's GUID.
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

const FIXED_HEADER: usize = 16;
const HASH_LEN: usize = 8;

/// One version of a format: its number and the length of its header tag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Version {
    pub number: u16,
    pub tag_len: usize,
}

/// A format: its magic, a name for messages, and the versions this build reads
/// (the last one is the version it writes).
#[derive(Clone, Copy, Debug)]
pub struct Format {
    pub magic: &'static [u8; 8],
    pub name: &'static str,
    pub versions: &'static [Version],
}

impl Format {
    /// The version this build writes.
    #[must_use]
    pub fn current(&self) -> Version {
        self.versions[self.versions.len() - 1]
    }

    fn version(&self, number: u16) -> Option<Version> {
        self.versions.iter().copied().find(|v| v.number == number)
    }

    fn readable(&self) -> String {
        let v: Vec<String> = self.versions.iter().map(|v| v.number.to_string()).collect();
        v.join(", ")
    }
}

/// Why bytes are not a frame of the expected format.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Fewer bytes than the header and checksum need, or than the header announces.
    Truncated {
        format: &'static str,
        len: usize,
        needed: usize,
    },
    /// More bytes than the header announces.
    TrailingBytes { format: &'static str, extra: usize },
    /// Other magic bytes: not this format.
    BadMagic { format: &'static str },
    /// A version this build does not read (`readable` lists those it does).
    UnsupportedVersion {
        format: &'static str,
        found: u16,
        readable: String,
    },
    /// The checksum does not match: the bytes were damaged.
    Corrupt { format: &'static str },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated {
                format,
                len,
                needed,
            } => write!(f, "{format} too short: length {len} bytes, {needed} needed"),
            Self::TrailingBytes { format, extra } => write!(
                f,
                "{format} has {extra} bytes more than its header announces"
            ),
            Self::BadMagic { format } => write!(f, "not a {format} (bad magic bytes)"),
            Self::UnsupportedVersion {
                format,
                found,
                readable,
            } => write!(
                f,
                "{format} format version {found} is not supported (this build reads {readable})"
            ),
            Self::Corrupt { format } => write!(f, "{format} is corrupt (checksum mismatch)"),
        }
    }
}

impl std::error::Error for FrameError {}

/// Why a payload does not hold what its format says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PayloadError {
    /// The payload ends inside `field`.
    Truncated { field: String },
    /// `field` holds an impossible value (a NaN, a flag of 2, a gait of 9...).
    BadValue { field: String, value: String },
    /// Bytes are left after the last field.
    TrailingBytes { extra: usize },
}

impl fmt::Display for PayloadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated { field } => write!(f, "the payload ends inside `{field}`"),
            Self::BadValue { field, value } => {
                write!(f, "`{field}` holds an impossible value ({value})")
            }
            Self::TrailingBytes { extra } => {
                write!(f, "{extra} bytes are left after the last field")
            }
        }
    }
}

impl std::error::Error for PayloadError {}

/// Appends little-endian values to a buffer.
#[derive(Debug, Default)]
pub struct Writer(Vec<u8>);

impl Writer {
    #[must_use]
    pub fn with_capacity(n: usize) -> Self {
        Self(Vec::with_capacity(n))
    }
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|&x| self.f64(x));
    }
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
    pub fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i64(&mut self, v: i64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.0.extend_from_slice(v);
    }
    /// A length-prefixed (u32) block, such as a nested frame.
    pub fn block(&mut self, v: &[u8]) {
        self.u32(u32::try_from(v.len()).unwrap_or(u32::MAX));
        self.bytes(v);
    }
    #[must_use]
    pub fn into_bytes(self) -> Vec<u8> {
        self.0
    }

    /// This buffer as the payload of a frame of `format`'s current version
    /// (whose tag must be empty).
    #[must_use]
    pub fn seal(self, format: &Format) -> Vec<u8> {
        seal(format, format.current().number, &[], &self.0)
    }
}

/// A frame of `format` version `version` with header tag `tag` around `payload`.
#[must_use]
pub fn seal(format: &Format, version: u16, tag: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(FIXED_HEADER + tag.len() + payload.len() + HASH_LEN);
    out.extend_from_slice(format.magic);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(tag);
    out.extend_from_slice(
        &u32::try_from(payload.len())
            .unwrap_or(u32::MAX)
            .to_le_bytes(),
    );
    out.extend_from_slice(payload);
    let hash = fnv1a64(&out);
    out.extend_from_slice(&hash.to_le_bytes());
    out
}

/// A checked frame: its version, header tag and payload.
#[derive(Clone, Copy, Debug)]
pub struct Opened<'a> {
    pub version: u16,
    pub tag: &'a [u8],
    pub payload: &'a [u8],
}

/// Checks magic, version, length and checksum of a whole buffer.
pub fn open<'a>(format: &Format, bytes: &'a [u8]) -> Result<Opened<'a>, FrameError> {
    let name = format.name;
    let too_short = |needed| FrameError::Truncated {
        format: name,
        len: bytes.len(),
        needed,
    };
    if bytes.len() < FIXED_HEADER + HASH_LEN {
        return Err(too_short(FIXED_HEADER + HASH_LEN));
    }
    if &bytes[0..8] != format.magic {
        return Err(FrameError::BadMagic { format: name });
    }
    let number = u16::from_le_bytes([bytes[8], bytes[9]]);
    let version = format
        .version(number)
        .ok_or_else(|| FrameError::UnsupportedVersion {
            format: name,
            found: number,
            readable: format.readable(),
        })?;
    let t = version.tag_len;
    if bytes.len() < FIXED_HEADER + t + HASH_LEN {
        return Err(too_short(FIXED_HEADER + t + HASH_LEN));
    }
    let mut len = [0u8; 4];
    len.copy_from_slice(&bytes[12 + t..16 + t]);
    let payload_len = u32::from_le_bytes(len) as usize;
    let end = FIXED_HEADER + t + payload_len;
    let needed = end + HASH_LEN;
    if bytes.len() < needed {
        return Err(too_short(needed));
    }
    if bytes.len() > needed {
        return Err(FrameError::TrailingBytes {
            format: name,
            extra: bytes.len() - needed,
        });
    }
    let mut hash = [0u8; 8];
    hash.copy_from_slice(&bytes[end..needed]);
    if fnv1a64(&bytes[..end]) != u64::from_le_bytes(hash) {
        return Err(FrameError::Corrupt { format: name });
    }
    Ok(Opened {
        version: number,
        tag: &bytes[12..12 + t],
        payload: &bytes[16 + t..end],
    })
}

/// Reads little-endian values from a payload; each read names its field for
/// the error.
#[derive(Debug)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    #[must_use]
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    fn take<const N: usize>(&mut self, field: &str) -> Result<[u8; N], PayloadError> {
        let s = self
            .pos
            .checked_add(N)
            .and_then(|end| self.bytes.get(self.pos..end))
            .ok_or_else(|| PayloadError::Truncated {
                field: field.to_owned(),
            })?;
        self.pos += N;
        let mut out = [0u8; N];
        out.copy_from_slice(s);
        Ok(out)
    }

    /// A finite f64.
    pub fn f64(&mut self, field: &str) -> Result<f64, PayloadError> {
        let v = f64::from_le_bytes(self.take(field)?);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad(field, v))
        }
    }
    pub fn f64s<const N: usize>(&mut self, field: &str) -> Result<[f64; N], PayloadError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(field)?;
        }
        Ok(out)
    }
    pub fn u8(&mut self, field: &str) -> Result<u8, PayloadError> {
        Ok(self.take::<1>(field)?[0])
    }
    /// 0 or 1.
    pub fn bool(&mut self, field: &str) -> Result<bool, PayloadError> {
        match self.u8(field)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(bad(field, b)),
        }
    }
    pub fn bools<const N: usize>(&mut self, field: &str) -> Result<[bool; N], PayloadError> {
        let mut out = [false; N];
        for v in &mut out {
            *v = self.bool(field)?;
        }
        Ok(out)
    }
    pub fn u16(&mut self, field: &str) -> Result<u16, PayloadError> {
        Ok(u16::from_le_bytes(self.take(field)?))
    }
    pub fn u32(&mut self, field: &str) -> Result<u32, PayloadError> {
        Ok(u32::from_le_bytes(self.take(field)?))
    }
    pub fn i64(&mut self, field: &str) -> Result<i64, PayloadError> {
        Ok(i64::from_le_bytes(self.take(field)?))
    }
    /// A block written by [`Writer::block`].
    pub fn block(&mut self, field: &str) -> Result<&'a [u8], PayloadError> {
        let n = self.u32(field)? as usize;
        let s = self
            .pos
            .checked_add(n)
            .and_then(|end| self.bytes.get(self.pos..end))
            .ok_or_else(|| PayloadError::Truncated {
                field: field.to_owned(),
            })?;
        self.pos += n;
        Ok(s)
    }
    /// `Ok` when every byte was read.
    pub fn finish(&self) -> Result<(), PayloadError> {
        match self.bytes.len() - self.pos {
            0 => Ok(()),
            extra => Err(PayloadError::TrailingBytes { extra }),
        }
    }
}

/// A [`PayloadError::BadValue`] of `field`.
#[must_use]
pub fn bad(field: &str, value: impl fmt::Display) -> PayloadError {
    PayloadError::BadValue {
        field: field.to_owned(),
        value: value.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEST: Format = Format {
        magic: b"TESTTEST",
        name: "test frame",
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

    #[test]
    fn a_frame_round_trips_and_every_damage_is_named() {
        let mut w = Writer::default();
        w.f64(1.5);
        w.bool(true);
        let bytes = w.seal(&TEST);
        let o = open(&TEST, &bytes).unwrap();
        assert_eq!((o.version, o.tag.len(), o.payload.len()), (2, 0, 9));
        let mut r = Reader::new(o.payload);
        assert_eq!(r.f64("a"), Ok(1.5));
        assert_eq!(r.bool("b"), Ok(true));
        assert_eq!(r.finish(), Ok(()));
        assert!(matches!(r.u8("c"), Err(PayloadError::Truncated { .. })));

        let old = seal(&TEST, 1, &[7; 8], &[1, 2, 3]);
        let o = open(&TEST, &old).unwrap();
        assert_eq!(
            (o.version, o.tag, o.payload),
            (1, &[7u8; 8][..], &[1u8, 2, 3][..])
        );

        let mut flipped = bytes.clone();
        flipped[17] ^= 1;
        assert!(matches!(
            open(&TEST, &flipped),
            Err(FrameError::Corrupt { .. })
        ));
        assert!(matches!(
            open(&TEST, &bytes[..bytes.len() - 1]),
            Err(FrameError::Truncated { .. })
        ));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(matches!(
            open(&TEST, &longer),
            Err(FrameError::TrailingBytes { extra: 1, .. })
        ));
        let mut future = bytes.clone();
        future[8] = 3;
        let e = open(&TEST, &future).unwrap_err();
        assert_eq!(
            e.to_string(),
            "test frame format version 3 is not supported (this build reads 1, 2)"
        );
        assert!(matches!(
            open(&TEST, b"NOTTESTS................"),
            Err(FrameError::BadMagic { .. })
        ));
    }
}
