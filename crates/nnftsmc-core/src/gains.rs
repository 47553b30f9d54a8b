//! Setting gains by name, so that scenario files, the Python API and sweeps can tune any controller without
//! code per controller: `gains.set("position.k1", &[2.0])` (one value broadcast to the three channels, or
//! three values, one per channel).
//!
//! Every gains struct implements [`Tunable`]; the controller's constructor validates the result once. The
//! impls are declared with `tunable!`: one list of `key => field` entries gives the key table, `set` and
//! `get`, so each key is written once.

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

/// A value one gain key holds, by its type: a scalar ([`Real`], one value), a per-channel gain ([`Vec3`], one
/// broadcast value or three) or a switch (`bool`, one value, `0` off). `tunable!` picks the rule from the
/// field's type, so a key cannot be declared with the wrong kind.
pub trait Gain {
    /// Writes the value from `value`, naming errors `name` (the key).
    ///
    /// # Errors
    /// As [`Tunable::set`].
    fn set_from(&mut self, name: &'static str, value: &[Real]) -> Result<()>;
    /// Reads the value into `out`, returning how many numbers it has.
    fn get_into(&self, out: &mut [Real; 3]) -> Option<usize>;
}

impl Gain for Real {
    fn set_from(&mut self, name: &'static str, value: &[Real]) -> Result<()> {
        set_scalar(self, name, value)
    }
    fn get_into(&self, out: &mut [Real; 3]) -> Option<usize> {
        get_scalar(*self, out)
    }
}

impl Gain for Vec3 {
    fn set_from(&mut self, name: &'static str, value: &[Real]) -> Result<()> {
        set_vec3(self, name, value)
    }
    fn get_into(&self, out: &mut [Real; 3]) -> Option<usize> {
        get_vec3(self, out)
    }
}

impl Gain for bool {
    fn set_from(&mut self, name: &'static str, value: &[Real]) -> Result<()> {
        set_flag(self, name, value)
    }
    fn get_into(&self, out: &mut [Real; 3]) -> Option<usize> {
        get_scalar(Real::from(u8::from(*self)), out)
    }
}

/// Gains whose key table is a constant: every type declared with `tunable!`. A table that holds such gains
/// under a prefix is built from this one at compile time.
pub trait GainTable: Tunable {
    /// Every key, in the order [`Tunable::keys`] gives them.
    const KEYS: &'static [&'static str];
}

/// One entry of a key table being built: the keys `prefix` + each of `keys` (a plain key is itself with the
/// single suffix `""`). Used by `tunable!`.
#[doc(hidden)]
#[derive(Debug, Clone, Copy)]
pub struct KeyPart {
    /// The entry's key, or its nested gains' prefix (`"observer."`, `""`).
    pub prefix: &'static str,
    /// The suffixes: `[""]` for a plain key, the nested gains' [`GainTable::KEYS`].
    pub keys: &'static [&'static str],
}

/// How many keys `parts` make.
#[doc(hidden)]
pub const fn key_count(parts: &[KeyPart]) -> usize {
    let (mut n, mut i) = (0, 0);
    while i < parts.len() {
        n += parts[i].keys.len();
        i += 1;
    }
    n
}

/// How many bytes the keys of `parts` take, end to end.
#[doc(hidden)]
pub const fn key_bytes(parts: &[KeyPart]) -> usize {
    let (mut n, mut i) = (0, 0);
    while i < parts.len() {
        let mut j = 0;
        while j < parts[i].keys.len() {
            n += parts[i].prefix.len() + parts[i].keys[j].len();
            j += 1;
        }
        i += 1;
    }
    n
}

/// The keys of `parts` end to end (`N` = [`key_bytes`]).
#[doc(hidden)]
pub const fn join_keys<const N: usize>(parts: &[KeyPart]) -> [u8; N] {
    let mut out = [0u8; N];
    let (mut n, mut i) = (0, 0);
    while i < parts.len() {
        let mut j = 0;
        while j < parts[i].keys.len() {
            let (prefix, key) = (parts[i].prefix.as_bytes(), parts[i].keys[j].as_bytes());
            let mut k = 0;
            while k < prefix.len() {
                out[n] = prefix[k];
                (n, k) = (n + 1, k + 1);
            }
            k = 0;
            while k < key.len() {
                out[n] = key[k];
                (n, k) = (n + 1, k + 1);
            }
            j += 1;
        }
        i += 1;
    }
    assert!(n == N, "join_keys: N is not key_bytes(parts)");
    out
}

/// The keys of `parts`, cut from `bytes` = [`join_keys`]`(parts)` (`M` = [`key_count`]).
#[doc(hidden)]
pub const fn split_keys<const M: usize>(
    bytes: &'static [u8],
    parts: &[KeyPart],
) -> [&'static str; M] {
    let mut out = [""; M];
    let mut rest = bytes;
    let (mut n, mut i) = (0, 0);
    while i < parts.len() {
        let mut j = 0;
        while j < parts[i].keys.len() {
            let (key, tail) = rest.split_at(parts[i].prefix.len() + parts[i].keys[j].len());
            out[n] = match core::str::from_utf8(key) {
                Ok(key) => key,
                Err(_) => panic!("split_keys: a key is cut inside a character"),
            };
            (rest, n, j) = (tail, n + 1, j + 1);
        }
        i += 1;
    }
    assert!(
        n == M && rest.is_empty(),
        "split_keys: M or bytes do not fit parts"
    );
    out
}

/// Declares a gains struct's keys once and derives its [`GainTable`] and [`Tunable`] impls from them:
///
/// ```text
/// tunable! { SurfaceGains { "alpha" => alpha, "beta" => beta, "gamma1" => gamma1, "gamma2" => gamma2 } }
/// tunable! { NnLoopGains { "" => surface: SurfaceGains, "k1" => k1, "observer." => observer: TanhGains, … } }
/// ```
///
/// An entry `"key" => field` is one key, whose kind (scalar, per-channel, switch, …) is the field's [`Gain`] impl
/// (`"key" => (inner.field)` or `(array[i])` for a value deeper inside); `"prefix." => field: Type` holds the keys of
/// `Type` (a [`GainTable`]) behind `prefix.` (`""` for gains whose keys are this struct's own). The key table lists the
/// entries in order, nested tables expanded in place; `set` names a nested error by its full key ([`Error::within`]),
/// and a key no entry takes is [`unknown`] (`get`: `None`).
macro_rules! tunable {
    ($ty:ty { $($key:literal => $field:tt $(: $inner:ty)?),+ $(,)? }) => {
        impl $crate::gains::GainTable for $ty {
            const KEYS: &'static [&'static str] = {
                const PARTS: &[$crate::gains::KeyPart] =
                    &[$($crate::gains::tunable!(@part $key $(, $inner)?)),+];
                const BYTES: [u8; $crate::gains::key_bytes(PARTS)] = $crate::gains::join_keys(PARTS);
                const KEYS: [&str; $crate::gains::key_count(PARTS)] =
                    $crate::gains::split_keys(&BYTES, PARTS);
                &KEYS
            };
        }

        impl $crate::gains::Tunable for $ty {
            fn keys(&self) -> &'static [&'static str] {
                <Self as $crate::gains::GainTable>::KEYS
            }

            fn set(&mut self, key: &str, value: &[$crate::Real]) -> $crate::error::Result<()> {
                $($crate::gains::tunable!(@set self, key, value, $key, $field $(, $inner)?);)+
                Err($crate::gains::unknown())
            }

            fn get(&self, key: &str, out: &mut [$crate::Real; 3]) -> Option<usize> {
                $($crate::gains::tunable!(@get self, key, out, $key, $field $(, $inner)?);)+
                None
            }
        }
    };
    (@part $key:literal) => {
        $crate::gains::KeyPart { prefix: $key, keys: &[""] }
    };
    (@part $prefix:literal, $inner:ty) => {
        $crate::gains::KeyPart { prefix: $prefix, keys: <$inner as $crate::gains::GainTable>::KEYS }
    };
    (@set $self:ident, $k:ident, $value:ident, $key:literal, ($($path:tt)+)) => {
        if $k == $key {
            return $crate::gains::Gain::set_from(&mut $self.$($path)+, $key, $value);
        }
    };
    (@set $self:ident, $k:ident, $value:ident, $key:literal, $field:tt) => {
        if $k == $key {
            return $crate::gains::Gain::set_from(&mut $self.$field, $key, $value);
        }
    };
    (@set $self:ident, $k:ident, $value:ident, $prefix:literal, $field:tt, $inner:ty) => {
        if let Some(rest) = $k.strip_prefix($prefix) {
            match $crate::gains::Tunable::set(&mut $self.$field, rest, $value) {
                // Not this entry's: another may take it (a `""` prefix takes every key).
                Err($crate::error::Error::Unknown { .. }) => {}
                done => {
                    let keys = <Self as $crate::gains::GainTable>::KEYS;
                    return done.map_err(|e| e.within($prefix, keys));
                }
            }
        }
    };
    (@get $self:ident, $k:ident, $out:ident, $key:literal, ($($path:tt)+)) => {
        if $k == $key {
            return $crate::gains::Gain::get_into(&$self.$($path)+, $out);
        }
    };
    (@get $self:ident, $k:ident, $out:ident, $key:literal, $field:tt) => {
        if $k == $key {
            return $crate::gains::Gain::get_into(&$self.$field, $out);
        }
    };
    (@get $self:ident, $k:ident, $out:ident, $prefix:literal, $field:tt, $inner:ty) => {
        let inner = |rest| $crate::gains::Tunable::get(&$self.$field, rest, $out);
        if let Some(n) = $k.strip_prefix($prefix).and_then(inner) {
            return Some(n);
        }
    };
}
pub(crate) use tunable;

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
