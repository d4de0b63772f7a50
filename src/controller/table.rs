//! The declaration of every parameter and input, once: a constant table of
//! [`Row`]s per kind ([`super::params::PARAMS`], [`super::params::INPUTS`]).
//!
//! A row holds the contract name, the description, the valid range with its
//! unit, and the field accessors. Validation ([`check`]), the state codec
//! ([`encode`], [`decode`]) and the FMU's variable table all iterate over these
//! tables, so adding a parameter is one row (besides its field in the struct
//! and its default, which `Params::default()` keeps: the start value is read
//! from it through the row's accessor). Rows are append-only: their order is
//! the order of the encoded state and of the FMU's value references.
//!
//! Nothing here knows FMI: `live` says whether a value may change during a run
//! (the FMU maps it onto `variability="tunable"`).

use std::fmt;

use super::params::{ConfigError, InvalidValue, Range};
use super::{Gait, JOINT_COUNT, LEG_COUNT, Leg, joint_name};
use crate::frame::{PayloadError, Reader, Writer, bad};

/// How many values a row stands for, and how they are named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// One value, named as the row.
    One,
    /// One per joint (see [`super::joint_index`]), named `<leg>.<joint>.<name>`.
    PerJoint,
    /// One per leg, named `<leg>.<name>`.
    PerLeg,
}

impl Scope {
    #[must_use]
    pub const fn count(self) -> usize {
        match self {
            Self::One => 1,
            Self::PerJoint => JOINT_COUNT,
            Self::PerLeg => LEG_COUNT,
        }
    }

    /// `LF.hip`, `LF`, or "" for element `index`.
    #[must_use]
    pub fn prefix(self, index: usize) -> String {
        match self {
            Self::One => String::new(),
            Self::PerJoint => joint_name(index),
            Self::PerLeg => Leg::ALL[index].name().to_owned(),
        }
    }
}

/// The type of a row's values, with its accessors (element index, value).
pub enum Value<T> {
    /// A real number with its closed valid range (and unit, in the range).
    Real {
        range: Range,
        get: fn(&T, usize) -> f64,
        set: fn(&mut T, usize, f64),
    },
    /// A Boolean switch.
    Bool {
        get: fn(&T, usize) -> bool,
        set: fn(&mut T, usize, bool),
    },
    /// An integer in `[min, max]`.
    Int {
        min: i64,
        max: i64,
        get: fn(&T, usize) -> i64,
        set: fn(&mut T, usize, i64),
    },
    /// A [`Gait`].
    Gait {
        get: fn(&T) -> Gait,
        set: fn(&mut T, Gait),
    },
}

/// One declared parameter or input (or one per joint or leg).
pub struct Row<T: 'static> {
    /// The contract name (after `<leg>.<joint>.` or `<leg>.` for per-joint
    /// and per-leg rows).
    pub name: &'static str,
    pub scope: Scope,
    /// What it is; `{}` stands for the joint or leg name of each element.
    pub description: &'static str,
    /// Whether it may change during a run (else only before the start).
    pub live: bool,
    pub value: Value<T>,
}

impl<T> fmt::Debug for Row<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Row")
            .field("name", &self.name)
            .field("scope", &self.scope)
            .finish_non_exhaustive()
    }
}

impl<T> Row<T> {
    /// The full name of element `index`, e.g. `RF.knee.angle`.
    #[must_use]
    pub fn element_name(&self, index: usize) -> String {
        match self.scope {
            Scope::One => self.name.to_owned(),
            s => format!("{}.{}", s.prefix(index), self.name),
        }
    }

    /// The description of element `index`.
    #[must_use]
    pub fn element_description(&self, index: usize) -> String {
        self.description.replace("{}", &self.scope.prefix(index))
    }

    /// Every element of this row.
    pub fn elements(&'static self) -> impl Iterator<Item = Element<T>> {
        (0..self.scope.count()).map(move |index| Element { row: self, index })
    }
}

/// One value of a row: the row and the element index.
pub struct Element<T: 'static> {
    pub row: &'static Row<T>,
    pub index: usize,
}

impl<T> Clone for Element<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Element<T> {}

impl<T> fmt::Debug for Element<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl<T> Element<T> {
    #[must_use]
    pub fn name(&self) -> String {
        self.row.element_name(self.index)
    }

    /// The value of a Real row (NaN for another type: the FMI layer checks types first).
    #[must_use]
    #[inline]
    pub fn real(&self, t: &T) -> f64 {
        match self.row.value {
            Value::Real { get, .. } => get(t, self.index),
            _ => f64::NAN,
        }
    }
    #[inline]
    pub fn set_real(&self, t: &mut T, v: f64) {
        if let Value::Real { set, .. } = self.row.value {
            set(t, self.index, v);
        }
    }
    #[must_use]
    pub fn boolean(&self, t: &T) -> bool {
        match self.row.value {
            Value::Bool { get, .. } => get(t, self.index),
            _ => false,
        }
    }
    pub fn set_boolean(&self, t: &mut T, v: bool) {
        if let Value::Bool { set, .. } = self.row.value {
            set(t, self.index, v);
        }
    }
    /// The value of an Int or Gait row (a gait by its enumeration value).
    #[must_use]
    pub fn integer(&self, t: &T) -> i64 {
        match self.row.value {
            Value::Int { get, .. } => get(t, self.index),
            Value::Gait { get, .. } => get(t) as i64,
            _ => 0,
        }
    }

    /// Checks `v` against the row's range (or gait values) without setting it.
    pub fn check_integer(&self, v: i64) -> Result<(), ConfigError> {
        match self.row.value {
            Value::Int { min, max, .. } if (min..=max).contains(&v) => Ok(()),
            Value::Int { min, max, .. } => Err(ConfigError::Integer {
                name: self.name(),
                value: v,
                min,
                max,
            }),
            Value::Gait { .. } => Gait::from_value(v).map(|_| ()),
            _ => Err(ConfigError::Combination(format!(
                "`{}` is not an integer",
                self.name()
            ))),
        }
    }

    /// Sets an Int or Gait row after [`Element::check_integer`].
    pub fn set_integer(&self, t: &mut T, v: i64) -> Result<(), ConfigError> {
        self.check_integer(v)?;
        match self.row.value {
            Value::Int { set, .. } => set(t, self.index, v),
            Value::Gait { set, .. } => set(t, Gait::from_value(v)?),
            _ => {}
        }
        Ok(())
    }
}

/// Checks every value of `rows` in `t` against its range; the first bad one
/// is the error, named by its contract name. Names are formatted only then.
pub fn check<T>(rows: &'static [Row<T>], t: &T) -> Result<(), ConfigError> {
    for row in rows {
        for i in 0..row.scope.count() {
            match row.value {
                Value::Real { range, get, .. } => {
                    let v = get(t, i);
                    if !range.contains(v) {
                        return Err(ConfigError::Value(InvalidValue {
                            name: row.element_name(i),
                            value: v,
                            range,
                        }));
                    }
                }
                Value::Int { min, max, get, .. } => {
                    let v = get(t, i);
                    if !(min..=max).contains(&v) {
                        return Err(ConfigError::Integer {
                            name: row.element_name(i),
                            value: v,
                            min,
                            max,
                        });
                    }
                }
                Value::Bool { .. } | Value::Gait { .. } => {}
            }
        }
    }
    Ok(())
}

/// Writes the number of rows (u16), then every value of `rows` in `t`, in
/// table order: Real as f64, Int as i64, Bool and Gait as u8.
pub fn encode<T>(rows: &'static [Row<T>], t: &T, w: &mut Writer) {
    w.u16(u16::try_from(rows.len()).unwrap_or(u16::MAX));
    encode_values(rows, t, w);
}

/// The values alone (format version 1 had no row count).
pub fn encode_values<T>(rows: &'static [Row<T>], t: &T, w: &mut Writer) {
    for row in rows {
        for i in 0..row.scope.count() {
            match row.value {
                Value::Real { get, .. } => w.f64(get(t, i)),
                Value::Int { get, .. } => w.i64(get(t, i)),
                Value::Bool { get, .. } => w.bool(get(t, i)),
                Value::Gait { get, .. } => w.u8(get(t) as u8),
            }
        }
    }
}

/// Reads what [`encode`] wrote into `t`: the rows written (at most the rows
/// of this build; rows added since keep their value in `t`, the default).
/// Ranges are not checked here (see [`check`]).
pub fn decode<T>(
    rows: &'static [Row<T>],
    what: &str,
    r: &mut Reader,
    t: &mut T,
) -> Result<(), PayloadError> {
    let field = format!("{what} count");
    let n = usize::from(r.u16(&field)?);
    if n > rows.len() {
        return Err(bad(
            &field,
            format_args!(
                "{n} rows, this build knows {}: written by a newer build",
                rows.len()
            ),
        ));
    }
    decode_values(&rows[..n], r, t)
}

/// Reads the values of exactly `rows` (format version 1).
pub fn decode_values<T>(
    rows: &'static [Row<T>],
    r: &mut Reader,
    t: &mut T,
) -> Result<(), PayloadError> {
    for row in rows {
        for i in 0..row.scope.count() {
            match row.value {
                Value::Real { set, .. } => set(t, i, r.f64(row.name)?),
                Value::Int { set, .. } => set(t, i, r.i64(row.name)?),
                Value::Bool { set, .. } => set(t, i, r.bool(row.name)?),
                Value::Gait { set, .. } => {
                    let v = r.u8(row.name)?;
                    set(
                        t,
                        Gait::from_value(i64::from(v)).map_err(|_| bad(row.name, v))?,
                    );
                }
            }
        }
    }
    Ok(())
}
