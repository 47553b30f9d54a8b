//! The crate's one error type: every constructor that validates returns it, naming the offending parameter.

use crate::Real;
use core::fmt;

/// A parameter that failed validation. `name` is the parameter's name as the docs (and the Python API) spell it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// The value is NaN or infinite.
    NotFinite {
        /// Parameter name.
        name: &'static str,
    },
    /// The value must be strictly positive.
    NotPositive {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: Real,
    },
    /// The value must be non-negative.
    Negative {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: Real,
    },
    /// The value lies outside an open or closed interval stated in `rule`.
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: Real,
        /// The rule it breaks, e.g. `"1 < gamma2 < 2"`.
        rule: &'static str,
    },
    /// Two parameters are inconsistent with each other (e.g. `rotor_speed_min >= rotor_speed_max`).
    Inconsistent {
        /// Parameter name.
        name: &'static str,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A name that is not known (a gain key, a controller or plant name): `name` says which kind of name.
    Unknown {
        /// The kind of name (`"gain"`, `"controller"`, `"plant"`).
        name: &'static str,
    },
    /// A fixed-capacity container would overflow (e.g. more trajectory segments than the core holds).
    Capacity {
        /// Parameter name.
        name: &'static str,
        /// The capacity.
        max: usize,
    },
}

impl Error {
    /// The name of the parameter the error is about.
    pub fn parameter(&self) -> &'static str {
        match *self {
            Error::NotFinite { name }
            | Error::NotPositive { name, .. }
            | Error::Negative { name, .. }
            | Error::OutOfRange { name, .. }
            | Error::Inconsistent { name, .. }
            | Error::Capacity { name, .. }
            | Error::Unknown { name } => name,
        }
    }

    /// The same error with its parameter named as `keys` spells it under `prefix`: nested gains name their
    /// own fields (`r`), the gains that hold them qualify the name on the way out (`observer.r`, then
    /// `position.observer.r`), so that the error names the key the user set. Unchanged when `keys` has no
    /// `prefix` + name.
    pub fn within(self, prefix: &str, keys: &'static [&'static str]) -> Self {
        let name = self.parameter();
        let full = keys.iter().copied().find(|k| {
            k.len() == prefix.len() + name.len() && k.starts_with(prefix) && k.ends_with(name)
        });
        match full {
            Some(full) => self.renamed(full),
            None => self,
        }
    }

    /// The same error about the parameter `name`.
    fn renamed(self, name: &'static str) -> Self {
        match self {
            Error::NotFinite { .. } => Error::NotFinite { name },
            Error::NotPositive { value, .. } => Error::NotPositive { name, value },
            Error::Negative { value, .. } => Error::Negative { name, value },
            Error::OutOfRange { value, rule, .. } => Error::OutOfRange { name, value, rule },
            Error::Inconsistent { rule, .. } => Error::Inconsistent { name, rule },
            Error::Capacity { max, .. } => Error::Capacity { name, max },
            Error::Unknown { .. } => self,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NotFinite { name } => write!(f, "{name} must be finite"),
            Error::NotPositive { name, value } => write!(f, "{name} must be positive, got {value}"),
            Error::Negative { name, value } => {
                write!(f, "{name} must be non-negative, got {value}")
            }
            Error::OutOfRange { name, value, rule } => write!(f, "{name} = {value} breaks {rule}"),
            Error::Inconsistent { name, rule } => write!(f, "{name}: {rule}"),
            Error::Capacity { name, max } => {
                write!(f, "{name}: wrong number of values (at most {max})")
            }
            Error::Unknown { name } => write!(f, "unknown {name}"),
        }
    }
}

impl core::error::Error for Error {}

/// `Result` with [`Error`].
pub type Result<T> = core::result::Result<T, Error>;

/// Checks `v` is finite.
pub fn finite(name: &'static str, v: Real) -> Result<Real> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::NotFinite { name })
    }
}

/// Checks `v` is finite and `> 0`.
pub fn positive(name: &'static str, v: Real) -> Result<Real> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(Error::NotPositive { name, value: v })
    }
}

/// Checks `v` is finite and `>= 0`.
pub fn non_negative(name: &'static str, v: Real) -> Result<Real> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(Error::Negative { name, value: v })
    }
}

/// Checks every element of `v` is finite.
pub fn finite3(name: &'static str, v: &crate::Vec3) -> Result<()> {
    v.iter().try_for_each(|&x| finite(name, x).map(|_| ()))
}

/// Checks every element of `v` is finite and `> 0`.
pub fn positive3(name: &'static str, v: &crate::Vec3) -> Result<()> {
    v.iter().try_for_each(|&x| positive(name, x).map(|_| ()))
}

/// Checks every element of `v` is finite and `>= 0`.
pub fn non_negative3(name: &'static str, v: &crate::Vec3) -> Result<()> {
    v.iter()
        .try_for_each(|&x| non_negative(name, x).map(|_| ()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_their_parameter() {
        let e = positive("mass", -1.0).unwrap_err();
        assert_eq!(e.parameter(), "mass");
        assert_eq!(
            finite("dt", Real::NAN).unwrap_err(),
            Error::NotFinite { name: "dt" }
        );
        assert!(non_negative("x", 0.0).is_ok());
    }
}
