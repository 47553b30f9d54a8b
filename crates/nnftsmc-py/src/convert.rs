//! Python values to core types and back. Only shapes, types and keys are checked here; values are validated
//! by the core (its errors name the parameter).

use crate::errors::invalid;
use nnftsmc_core::state::{Disturbance, DisturbanceKind, Reference, State};
use nnftsmc_core::{Real, Vec3};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyFloat, PyList, PyString, PyTuple};

/// `Ok` for `None` or a callable, else a `ParameterError` naming `name`.
pub(crate) fn callable(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<()> {
    match obj {
        Some(f) if !f.is_callable() => Err(invalid(
            name,
            format_args!("{name}: expected a callable, got {}", type_name(f)),
        )),
        _ => Ok(()),
    }
}

/// A number.
pub(crate) fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Real> {
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(f.value());
    }
    if obj.is_instance_of::<PyString>() {
        return Err(invalid(
            name,
            format_args!("{name}: expected a number, got a string"),
        ));
    }
    obj.extract::<Real>().map_err(|_| {
        invalid(
            name,
            format_args!("{name}: expected a number, got {}", type_name(obj)),
        )
    })
}

/// Exactly three numbers (a list, tuple or 1-D array).
pub(crate) fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec3> {
    // Fast paths for the common shapes (a per-step `update` converts seven of these): a tuple or list of
    // three floats, a contiguous float64 array of three. Anything else takes the general path below, which
    // gives the same values or the same errors.
    if let Some(v) = vec3_fast(obj) {
        return Ok(v);
    }
    let values = numbers(obj, name)?;
    match values[..] {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(invalid(
            name,
            format_args!("{name}: expected 3 numbers, got {}", values.len()),
        )),
    }
}

/// Three floats from a tuple, a list or a float64 array, without building an error on the way; `None` to take
/// the general path.
fn vec3_fast(obj: &Bound<'_, PyAny>) -> Option<Vec3> {
    let float = |item: Borrowed<'_, '_, PyAny>| item.cast::<PyFloat>().ok().map(|f| f.value());
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() == 3 {
            return Some(Vec3::new(
                float(t.get_borrowed_item(0).ok()?)?,
                float(t.get_borrowed_item(1).ok()?)?,
                float(t.get_borrowed_item(2).ok()?)?,
            ));
        }
    } else if let Ok(l) = obj.cast::<PyList>() {
        if l.len() == 3 {
            return Some(Vec3::new(
                float(l.get_item(0).ok()?.as_borrowed())?,
                float(l.get_item(1).ok()?.as_borrowed())?,
                float(l.get_item(2).ok()?.as_borrowed())?,
            ));
        }
    } else if let Ok(a) = obj.cast::<PyArray1<Real>>() {
        if let Ok(ro) = a.try_readonly() {
            if let Ok([x, y, z]) = ro.as_slice() {
                return Some(Vec3::new(*x, *y, *z));
            }
        }
    }
    None
}

/// One number or a sequence of numbers.
pub(crate) fn numbers(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Real>> {
    if obj.is_instance_of::<PyString>() {
        return Err(invalid(
            name,
            format_args!("{name}: expected numbers, got a string"),
        ));
    }
    if let Ok(v) = obj.extract::<Real>() {
        return Ok(vec![v]);
    }
    obj.extract::<Vec<Real>>().map_err(|_| {
        invalid(
            name,
            format_args!(
                "{name}: expected a flat sequence of numbers, got {}",
                type_name(obj)
            ),
        )
    })
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an unknown type".into())
}

/// A dict, checked against the keys it may hold; `what` names it in errors.
pub(crate) fn dict<'a, 'py>(
    obj: &'a Bound<'py, PyAny>,
    what: &str,
    allowed: &[&str],
) -> PyResult<&'a Bound<'py, PyDict>> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        invalid(
            what,
            format_args!("{what}: expected a dict, got {}", type_name(obj)),
        )
    })?;
    for key in d.keys() {
        let key: String = key
            .extract()
            .map_err(|_| invalid(what, format_args!("{what}: keys must be strings")))?;
        if !allowed.contains(&key.as_str()) {
            let path = format!("{what}.{key}");
            return Err(invalid(
                &path,
                format_args!("{path}: unknown key (known: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(d)
}

/// A field of a dict or an attribute of an object (so a `Plant` can be passed where a state is expected);
/// `None` when absent or `None`.
pub(crate) fn field<'py>(
    obj: &Bound<'py, PyAny>,
    key: &str,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(lookup(obj, &PyString::new(obj.py(), key))?.0)
}

/// A required field, see [`field`].
pub(crate) fn required<'py>(
    obj: &Bound<'py, PyAny>,
    key: &str,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    field(obj, key)?.ok_or_else(|| {
        let path = format!("{what}.{key}");
        invalid(&path, format_args!("{path}: missing"))
    })
}

fn vec3_or_zero(obj: &Bound<'_, PyAny>, key: &str, what: &str) -> PyResult<Vec3> {
    field(obj, key)?
        .map(|v| vec3(&v, &format!("{what}.{key}")))
        .transpose()
        .map(|v| v.unwrap_or_else(Vec3::zeros))
}

/// A field looked up by a Python string (interned by the per-step conversions, so that they build none): a
/// dict's item or an object's attribute, `None` when absent or `None`; also whether a dict holds the key at
/// all (even as `None`).
fn lookup<'py>(
    obj: &Bound<'py, PyAny>,
    key: &Bound<'py, PyString>,
) -> PyResult<(Option<Bound<'py, PyAny>>, bool)> {
    let value = if let Ok(d) = obj.cast::<PyDict>() {
        d.get_item(key)?
    } else if obj.hasattr(key)? {
        Some(obj.getattr(key)?)
    } else {
        None
    };
    let present = value.is_some();
    Ok((value.filter(|v| !v.is_none()), present))
}

/// Interned Python strings of a core key list ([`State::KEYS`], [`Reference::KEYS`]), made on first use, so
/// that a per-step conversion builds no string.
fn interned<const N: usize>(
    py: Python<'_>,
    cell: &'static PyOnceLock<[Py<PyString>; N]>,
    keys: [&str; N],
) -> &'static [Py<PyString>; N] {
    cell.get_or_init(py, || keys.map(|k| PyString::intern(py, k).unbind()))
}

/// [`vec3`] of the value of `what.key`, its path built only for an error.
fn vec3_at(obj: &Bound<'_, PyAny>, what: &str, key: &str) -> PyResult<Vec3> {
    vec3_fast(obj).map_or_else(|| vec3(obj, &format!("{what}.{key}")), Ok)
}

/// [`real`] of the value of `what.key`, its path built only for an error.
fn real_at(obj: &Bound<'_, PyAny>, what: &str, key: &str) -> PyResult<Real> {
    if obj.is_instance_of::<PyString>() {
        return real(obj, &format!("{what}.{key}"));
    }
    obj.extract::<Real>()
        .or_else(|_| real(obj, &format!("{what}.{key}")))
}

/// A state from a dict or an object with the vectors of [`State::KEYS`] (each three numbers; all required,
/// so a typo cannot silently zero a field).
pub(crate) fn state(obj: &Bound<'_, PyAny>) -> PyResult<State> {
    static KEYS: PyOnceLock<[Py<PyString>; 4]> = PyOnceLock::new();
    let py = obj.py();
    let mut vectors = [Vec3::zeros(); 4];
    for ((v, key), name) in vectors
        .iter_mut()
        .zip(interned(py, &KEYS, State::KEYS))
        .zip(State::KEYS)
    {
        *v = match lookup(obj, key.bind(py))?.0 {
            Some(value) => vec3_at(&value, "state", name)?,
            None => {
                let path = format!("state.{name}");
                return Err(invalid(&path, format_args!("{path}: missing")));
            }
        };
    }
    Ok(State::from_vectors(vectors))
}

/// A reference from a dict (or object) with the keys of [`Reference::KEYS`]: `position` required, the
/// derivatives and yaw default to zero.
pub(crate) fn reference(obj: &Bound<'_, PyAny>) -> PyResult<Reference> {
    static KEYS: PyOnceLock<[Py<PyString>; 6]> = PyOnceLock::new();
    let py = obj.py();
    let mut values: [Option<Bound<'_, PyAny>>; 6] = Default::default();
    let mut present = 0;
    for (value, key) in values.iter_mut().zip(interned(py, &KEYS, Reference::KEYS)) {
        let (v, here) = lookup(obj, key.bind(py))?;
        *value = v;
        present += usize::from(here);
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        if d.len() != present {
            // a key that is not a reference key: the full check names it
            dict(obj, "reference", &Reference::KEYS)?;
        }
    }
    let [position, velocity, acceleration, yaw, yaw_rate, yaw_acceleration] = values;
    let [_, k_velocity, k_acceleration, k_yaw, k_yaw_rate, k_yaw_acceleration] = Reference::KEYS;
    let v3 = |v: Option<Bound<'_, PyAny>>, key: &str| {
        v.map_or(Ok(Vec3::zeros()), |v| vec3_at(&v, "reference", key))
    };
    let r = |v: Option<Bound<'_, PyAny>>, key: &str| {
        v.map_or(Ok(0.0), |v| real_at(&v, "reference", key))
    };
    Ok(Reference {
        position: match position {
            Some(p) => vec3_at(&p, "reference", Reference::KEYS[0])?,
            None => {
                let path = format!("reference.{}", Reference::KEYS[0]);
                return Err(invalid(&path, format_args!("{path}: missing")));
            }
        },
        velocity: v3(velocity, k_velocity)?,
        acceleration: v3(acceleration, k_acceleration)?,
        yaw: r(yaw, k_yaw)?,
        yaw_rate: r(yaw_rate, k_yaw_rate)?,
        yaw_acceleration: r(yaw_acceleration, k_yaw_acceleration)?,
    })
}

/// A disturbance kind by its core name ([`DisturbanceKind::name`]: `"force"` or `"acceleration"`).
pub(crate) fn disturbance_kind(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<DisturbanceKind> {
    let names = DisturbanceKind::ALL.map(DisturbanceKind::name);
    let s: String = obj.extract().map_err(|_| {
        let quoted = names.map(|n| format!("{n:?}")).join(" or ");
        invalid(name, format_args!("{name}: expected {quoted}"))
    })?;
    DisturbanceKind::from_name(&s).ok_or_else(|| {
        invalid(
            name,
            format_args!("{name}: unknown kind {s:?} (known: {})", names.join(", ")),
        )
    })
}

/// A disturbance from `{"kind": "force" | "acceleration", "linear": 3 numbers, "angular": 3 numbers}`
/// ([`Disturbance::KEYS`]; `kind` defaults to `"force"`, the vectors to zero).
pub(crate) fn disturbance(obj: &Bound<'_, PyAny>) -> PyResult<Disturbance> {
    let [k_kind, k_linear, k_angular] = Disturbance::KEYS;
    dict(obj, "disturbance", &Disturbance::KEYS)?;
    let kind = field(obj, k_kind)?
        .map(|k| disturbance_kind(&k, "disturbance.kind"))
        .transpose()?
        .unwrap_or_default();
    Ok(Disturbance {
        kind,
        linear: vec3_or_zero(obj, k_linear, "disturbance")?,
        angular: vec3_or_zero(obj, k_angular, "disturbance")?,
    })
}

/// A 3-vector as a new `(3,)` array.
pub(crate) fn array3<'py>(py: Python<'py>, v: &Vec3) -> Bound<'py, PyArray1<Real>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// Rows of three, `(n, 3)`, from a flat row-major buffer (moved, not copied).
pub(crate) fn rows3(py: Python<'_>, flat: Vec<Real>) -> PyResult<Bound<'_, PyArray2<Real>>> {
    let n = flat.len() / 3;
    PyArray1::from_vec(py, flat).reshape([n, 3])
}
