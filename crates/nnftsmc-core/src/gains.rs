//! Setting gains by name, so that scenario files, the Python API and sweeps can tune any controller without
//! code per controller: `gains.set("position.k1", &[2.0])` (one value broadcast to the three channels, or
//! three values, one per channel).
//!
//! Every gains struct implements [`Tunable`]; the controller's constructor validates the result once.

use crate::error::{Error, Result};
use crate::{Real, Vec3};

/// Gains that can be read and written by key.
pub trait Tunable {
    /// Every key [`Tunable::set`] accepts, e.g. `"position.k1"`, `"attitude.observer.r"`.
    fn keys(&self) -> &'static [&'static str];
    /// Sets `key` to `value`: one number for a scalar gain; one (broadcast) or three for a per-channel gain.
    ///
    /// # Errors
    /// [`Error::Unknown`] (`name: "gain"`) for a key not in [`Tunable::keys`]; [`Error::Capacity`] for the wrong
    /// number of values; [`Error::NotFinite`] for NaN or infinite values. Range rules are checked by the
    /// controller's constructor.
    fn set(&mut self, key: &str, value: &[Real]) -> Result<()>;
    /// Reads `key` into `out`, returning how many values it has (1 or 3), or `None` for an unknown key.
    fn get(&self, key: &str, out: &mut [Real; 3]) -> Option<usize>;
}

/// Writes a per-channel gain from one (broadcast) or three values.
///
/// # Errors
/// [`Error::Capacity`] for another count, [`Error::NotFinite`] for a non-finite value.
pub fn set_vec3(target: &mut Vec3, name: &'static str, value: &[Real]) -> Result<()> {
    if value.iter().any(|v| !v.is_finite()) {
        return Err(Error::NotFinite { name });
    }
    match *value {
        [v] => *target = Vec3::repeat(v),
        [x, y, z] => *target = Vec3::new(x, y, z),
        _ => return Err(Error::Capacity { name, max: 3 }),
    }
    Ok(())
}

/// Writes a scalar gain from exactly one value.
///
/// # Errors
/// [`Error::Capacity`] for another count, [`Error::NotFinite`] for a non-finite value.
pub fn set_scalar(target: &mut Real, name: &'static str, value: &[Real]) -> Result<()> {
    match *value {
        [v] if v.is_finite() => {
            *target = v;
            Ok(())
        }
        [_] => Err(Error::NotFinite { name }),
        _ => Err(Error::Capacity { name, max: 1 }),
    }
}

/// Writes a switch (`0` off, anything else on) from exactly one value.
///
/// # Errors
/// As [`set_scalar`].
pub fn set_flag(target: &mut bool, name: &'static str, value: &[Real]) -> Result<()> {
    let mut v = 0.0;
    set_scalar(&mut v, name, value)?;
    *target = v != 0.0;
    Ok(())
}

/// Reads a per-channel gain.
pub fn get_vec3(v: &Vec3, out: &mut [Real; 3]) -> Option<usize> {
    out.copy_from_slice(v.as_slice());
    Some(3)
}

/// Reads a scalar gain.
pub fn get_scalar(v: Real, out: &mut [Real; 3]) -> Option<usize> {
    out[0] = v;
    Some(1)
}

/// The error for a key not in the table.
pub fn unknown() -> Error {
    Error::Unknown { name: "gain" }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setters_broadcast_and_reject() {
        let mut v = Vec3::zeros();
        set_vec3(&mut v, "k1", &[2.0]).unwrap();
        assert_eq!(v, Vec3::repeat(2.0));
        set_vec3(&mut v, "k1", &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(v, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(
            set_vec3(&mut v, "k1", &[1.0, 2.0]).unwrap_err().parameter(),
            "k1"
        );
        assert!(set_vec3(&mut v, "k1", &[Real::NAN]).is_err());
        let mut s = 0.0;
        assert!(set_scalar(&mut s, "r", &[1.0, 2.0]).is_err());
        set_scalar(&mut s, "r", &[4.0]).unwrap();
        assert_eq!(s, 4.0);
        let mut b = false;
        set_flag(&mut b, "freeze", &[1.0]).unwrap();
        assert!(b);
    }
}
