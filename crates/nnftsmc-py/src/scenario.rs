//! Scenarios as plain Python data, to and from the core's `Scenario`, and the functions that evaluate them.
//!
//! The dict layout is the core's [`Scenario::layout`] (the module exports it as `SCENARIO_LAYOUT`): a dict of
//! its top-level values and tables, each value by its shape. Every value is required but the optional ones
//! (the `uncertainty` table and everything in it: absent keys keep the core's defaults, no uncertainty); a
//! missing or bad value is named by its path (`initial.position`, `uncertainty.rotor_loss.rotor`). Today:
//!
//! ```text
//! {"duration": s, "mass_error": Δm/m0, "inertia_error": [3] | e, "setpoint": bool, "steady_state_window": s,
//!  "initial": {"position": [3], "velocity": [3], "attitude": [3], "attitude_rate": [3]},
//!  "reference": {"x": signal, "y": signal, "z": signal, "yaw": signal},
//!  "disturbance": {"kind": "force" | "acceleration", "linear": [signal x3], "angular": [signal x3]},
//!  "uncertainty": {"quadratic_drag": [3] | c, "parasitic_drag": [3] | c,      (N/(m/s)², default 0)
//!                  "ground_effect": {"gain": k, "height": h},                  (default k = 0, h = 0.1 m)
//!                  "rotor_loss": {"time": s, "rotor": 0..3, "fraction": f},   (default 0, 0, 0)
//!                  "payload": {"time": s, "mass_fraction": f}}}               (default 0, 0)
//! signal  = [segment, ...]   (increasing starts, at most MAX_SEGMENTS)
//! segment = {"start": s, "poly": [c0, c1, c2], "sin": [A, ω, φ], "exp": [B, k, c]}   (poly/sin/exp default 0)
//! ```
//!
//! A segment is `c0 + c1 t + c2 t² + A sin(ω t + φ) + B exp(k t + c)` from `start` on (`t` is absolute time);
//! the uncertainty's formulas are `nnftsmc_core::uncertainty`'s.

use crate::convert::{self, dict, disturbance_kind, required, vec3};
use crate::errors::{invalid, IntoPyResult};
use nnftsmc_core::layout::{Field, Slot};
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::trajectory::{Segment, Signal, MAX_SEGMENTS};
use nnftsmc_core::{Disturbance, Real, Reference, Vec3};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// Exactly three numbers.
fn triple(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[Real; 3]> {
    let v = vec3(obj, name)?;
    Ok([v.x, v.y, v.z])
}

/// A segment from its dict (the core's [`Segment::layout`]); `what` names it (`reference.x[0]`).
fn segment(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Segment> {
    let mut s = Segment::default();
    decode(obj, what, &format!("{what}."), s.layout())?;
    Ok(s)
}

fn signal(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Signal> {
    let list = obj
        .cast::<PyList>()
        .map_err(|_| invalid(what, format_args!("{what}: expected a list of segments")))?;
    if list.len() > MAX_SEGMENTS {
        return Err(invalid(
            what,
            format_args!("{what}: {} segments, at most {MAX_SEGMENTS}", list.len()),
        ));
    }
    let mut segments = [Segment::default(); MAX_SEGMENTS];
    for (i, (slot, item)) in segments.iter_mut().zip(list.iter()).enumerate() {
        *slot = segment(&item, &format!("{what}[{i}]"))?;
    }
    Signal::new(&segments[..list.len()]).py_in(what)
}

fn signals3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[Signal; 3]> {
    let list = obj
        .cast::<PyList>()
        .ok()
        .filter(|l| l.len() == 3)
        .ok_or_else(|| invalid(what, format_args!("{what}: expected a list of 3 signals")))?;
    let mut out = [Signal::default(); 3];
    for (i, (slot, item)) in out.iter_mut().zip(list.iter()).enumerate() {
        *slot = signal(&item, &format!("{what}[{i}]"))?;
    }
    Ok(out)
}

/// Three numbers, or one for the three axes.
fn broadcast3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec3> {
    match convert::numbers(obj, name)?[..] {
        [c] => Ok(Vec3::repeat(c)),
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        ref v => Err(invalid(
            name,
            format_args!("{name}: expected 1 or 3 numbers, got {}", v.len()),
        )),
    }
}

/// A rotor index: an integer (0 to 3; the core checks the range).
fn rotor_index(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    obj.extract::<bool>()
        .is_err()
        .then(|| obj.extract::<usize>().ok())
        .flatten()
        .ok_or_else(|| {
            invalid(
                name,
                format_args!("{name}: expected a rotor index 0, 1, 2 or 3"),
            )
        })
}

/// The keys of the table at `table` (`[]` for the top level) among `paths`, in their order: the next key of
/// every path below it.
fn table_keys(paths: &[&'static [&'static str]], table: &[&'static str]) -> Vec<&'static str> {
    let mut keys = Vec::new();
    for path in paths {
        if let Some((&key, _)) = path.strip_prefix(table).and_then(<[&str]>::split_first) {
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
    }
    keys
}

/// The values of `layout` from the dict `obj`, written to their slots. Each table is checked for unknown keys
/// when first met; a missing value or table is named by its path (a missing optional one keeps its default,
/// `None` counting as missing). `what` names `obj` in the errors about its own keys (`scenario`,
/// `reference.x[0]`), `prefix` starts every other name (`""` for a scenario, whose values are named by their
/// paths alone: `initial.position`).
fn decode<const N: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    prefix: &str,
    layout: [Field<'_>; N],
) -> PyResult<()> {
    let paths = layout.each_ref().map(|f| f.path);
    let name = |table: &[&str]| match table {
        [] => what.to_string(),
        _ => format!("{prefix}{}", table.join(".")),
    };
    // the tables met so far, by path: a dict, or `None` where an optional table is absent
    let mut tables: Vec<(&[&str], Option<Bound<'_, PyAny>>)> = Vec::new();
    for Field {
        path,
        optional,
        slot,
    } in layout
    {
        let Some((key, table)) = path.split_last() else {
            continue;
        };
        // the holder of `key`: the tables on its path in turn, each met once
        for depth in 0..=table.len() {
            if tables.iter().any(|(t, _)| *t == &table[..depth]) {
                continue;
            }
            let found = match depth.checked_sub(1) {
                None => Some(obj.clone()),
                Some(up) => match tables.iter().find(|(t, _)| *t == &table[..up]) {
                    Some((_, Some(parent))) if optional => convert::field(parent, table[up])?,
                    Some((_, Some(parent))) => {
                        Some(required(parent, table[up], &name(&table[..up]))?)
                    }
                    _ => None,
                },
            };
            if let Some(d) = &found {
                dict(
                    d,
                    &name(&table[..depth]),
                    &table_keys(&paths, &table[..depth]),
                )?;
            }
            tables.push((&table[..depth], found));
        }
        let holder = tables
            .iter()
            .find(|(t, _)| *t == table)
            .and_then(|(_, d)| d.clone());
        let Some(holder) = holder else {
            continue;
        };
        let value = match (convert::field(&holder, key)?, optional) {
            (Some(v), _) => v,
            (None, true) => continue,
            (None, false) => required(&holder, key, &name(table))?,
        };
        let name = format!("{prefix}{}", path.join("."));
        match slot {
            Slot::Number(x) => *x = convert::real(&value, &name)?,
            Slot::Vector(x) => *x = vec3(&value, &name)?,
            Slot::Triple(x) => {
                for (x, v) in x.into_iter().zip(triple(&value, &name)?) {
                    *x = v;
                }
            }
            Slot::Broadcast(x) => *x = broadcast3(&value, &name)?,
            Slot::Flag(x) => {
                *x = value
                    .extract()
                    .map_err(|_| invalid(&name, format_args!("{name}: expected a bool")))?
            }
            Slot::Signal(x) => *x = signal(&value, &name)?,
            Slot::Signals(x) => *x = signals3(&value, &name)?,
            Slot::Kind(x) => *x = disturbance_kind(&value, &name)?,
            Slot::Rotor(x) => *x = rotor_index(&value, &name)?,
        }
    }
    Ok(())
}

/// A core scenario from the dict layout above ([`Scenario::layout`]), validated.
pub(crate) fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let mut s = Scenario::default();
    decode(obj, "scenario", "", s.layout())?;
    s.validate().py()?;
    Ok(s)
}

/// The dict of every value of `layout`, in its order, tables nested.
fn encode<'py, const N: usize>(
    py: Python<'py>,
    layout: [Field<'_>; N],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for Field { path, slot, .. } in layout {
        let Some((key, table)) = path.split_last() else {
            continue;
        };
        let mut target = d.clone();
        for t in table {
            target = match target.get_item(t)? {
                Some(sub) => sub.cast_into::<PyDict>()?,
                None => {
                    let sub = PyDict::new(py);
                    target.set_item(t, &sub)?;
                    sub
                }
            };
        }
        match slot {
            Slot::Number(x) => target.set_item(key, *x)?,
            Slot::Vector(v) | Slot::Broadcast(v) => target.set_item(key, v.as_slice().to_vec())?,
            Slot::Triple(x) => target.set_item(key, x.map(|x| *x).to_vec())?,
            Slot::Flag(x) => target.set_item(key, *x)?,
            Slot::Signal(x) => target.set_item(key, signal_to_py(py, x)?)?,
            Slot::Signals(x) => target.set_item(key, signals3_to_py(py, x)?)?,
            Slot::Kind(x) => target.set_item(key, x.name())?,
            Slot::Rotor(x) => target.set_item(key, *x)?,
        }
    }
    Ok(d)
}

fn signal_to_py<'py>(py: Python<'py>, s: &Signal) -> PyResult<Bound<'py, PyList>> {
    let items = s
        .segments()
        .iter()
        .map(|seg| encode(py, { *seg }.layout()))
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

fn signals3_to_py<'py>(py: Python<'py>, s: &[Signal; 3]) -> PyResult<Bound<'py, PyList>> {
    let items = s
        .iter()
        .map(|sig| signal_to_py(py, sig))
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

/// The dict layout of a core scenario: every value of [`Scenario::layout`], in its order.
pub(crate) fn to_py<'py>(py: Python<'py>, s: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    encode(py, { *s }.layout())
}

/// A layout as plain data: `(path, shape, optional)` for each value, in its order
/// (`(("initial", "position"), "vector", False)`, …).
fn rows<'py, const N: usize>(
    py: Python<'py>,
    layout: [Field<'_>; N],
) -> PyResult<Bound<'py, PyTuple>> {
    let rows = layout
        .iter()
        .map(|f| Ok((PyTuple::new(py, f.path)?, f.slot.shape(), f.optional)))
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, rows)
}

/// The module's `SCENARIO_LAYOUT` ([`Scenario::layout`]).
pub(crate) fn scenario_layout(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    rows(py, Scenario::default().layout())
}

/// The module's `SEGMENT_LAYOUT` ([`Segment::layout`]).
pub(crate) fn segment_layout(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    rows(py, Segment::default().layout())
}

/// The built-in scenario of the paper's simulation `n` (1, 2 or 3), as the core defines it, in the dict layout.
#[pyfunction]
pub(crate) fn paper_scenario<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    // any object: a huge int is the named error below, not an OverflowError
    let s = n
        .extract::<i64>()
        .ok()
        .and_then(|n| u8::try_from(n).ok())
        .and_then(scenario::paper)
        .ok_or_else(|| {
            invalid(
                "n",
                format_args!("n: the paper has simulations 1, 2 and 3, not {n}"),
            )
        })?;
    to_py(py, &s)
}

/// Real times from any array-like: complex values are refused (numpy would drop their imaginary part with
/// only a warning), as are non-finite ones.
fn times<'py>(t: &Bound<'py, PyAny>) -> PyResult<Vec<Real>> {
    let numpy = t.py().import("numpy")?;
    if numpy
        .call_method1("iscomplexobj", (t,))?
        .extract::<bool>()?
    {
        return Err(invalid("t", "t must be real numbers"));
    }
    let t: PyArrayLike1<'py, Real, AllowTypeChange> = t
        .extract()
        .map_err(|_| invalid("t", "t must be a number or a 1-D array of real numbers"))?;
    let t = t
        .as_slice()
        .map(<[Real]>::to_vec)
        .unwrap_or_else(|_| t.as_array().to_vec());
    if t.iter().any(|x| !x.is_finite()) {
        return Err(invalid("t", "t must be finite"));
    }
    Ok(t)
}

/// The scenario's reference at times `t` (1-D): a dict of `position`, `velocity`, `acceleration` (`(n, 3)`)
/// and `yaw`, `yaw_rate`, `yaw_acceleration` (`(n,)`), exactly as the core evaluates it (raw set-points for
/// set-point scenarios).
#[pyfunction]
pub(crate) fn reference<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = from_py(scenario)?;
    let t = times(t)?;
    let (mut p, mut v, mut a) = (Vec::new(), Vec::new(), Vec::new());
    let (mut yaw, mut yaw_rate, mut yaw_acc) = (Vec::new(), Vec::new(), Vec::new());
    for &ti in &t {
        let r = s.trajectory.reference(ti);
        p.extend_from_slice(r.position.as_slice());
        v.extend_from_slice(r.velocity.as_slice());
        a.extend_from_slice(r.acceleration.as_slice());
        yaw.push(r.yaw);
        yaw_rate.push(r.yaw_rate);
        yaw_acc.push(r.yaw_acceleration);
    }
    let [k_position, k_velocity, k_acceleration, k_yaw, k_yaw_rate, k_yaw_acceleration] =
        Reference::KEYS;
    let d = PyDict::new(py);
    d.set_item(k_position, convert::rows3(py, p)?)?;
    d.set_item(k_velocity, convert::rows3(py, v)?)?;
    d.set_item(k_acceleration, convert::rows3(py, a)?)?;
    d.set_item(k_yaw, PyArray1::from_vec(py, yaw))?;
    d.set_item(k_yaw_rate, PyArray1::from_vec(py, yaw_rate))?;
    d.set_item(k_yaw_acceleration, PyArray1::from_vec(py, yaw_acc))?;
    Ok(d)
}

/// The scenario's disturbance at times `t` (1-D): a dict of `kind` and `linear`, `angular` (`(n, 3)`).
#[pyfunction]
pub(crate) fn disturbance<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = from_py(scenario)?;
    let t = times(t)?;
    let (mut linear, mut angular) = (Vec::new(), Vec::new());
    for &ti in &t {
        let d = s.disturbance.at(ti);
        linear.extend_from_slice(d.linear.as_slice());
        angular.extend_from_slice(d.angular.as_slice());
    }
    let [k_kind, k_linear, k_angular] = Disturbance::KEYS;
    let d = PyDict::new(py);
    d.set_item(k_kind, s.disturbance.kind.name())?;
    d.set_item(k_linear, convert::rows3(py, linear)?)?;
    d.set_item(k_angular, convert::rows3(py, angular)?)?;
    Ok(d)
}

/// Validates a scenario dict (raising `ValueError` naming the first bad value) and returns it normalised
/// through the core (floats, all segment parts present).
#[pyfunction]
pub(crate) fn check_scenario<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    to_py(py, &from_py(scenario)?)
}
