//! Scenarios as plain Python data, to and from the core's `Scenario`, and the functions that evaluate them.
//!
//! The dict layout (every key required except where a default is stated):
//!
//! ```text
//! {"duration": s, "mass_error": Δm/m0, "inertia_error": [3], "setpoint": bool, "steady_state_window": s,
//!  "initial": {"position": [3], "velocity": [3], "attitude": [3], "attitude_rate": [3]},
//!  "reference": {"x": signal, "y": signal, "z": signal, "yaw": signal},
//!  "disturbance": {"kind": "force" | "acceleration", "linear": [signal x3], "angular": [signal x3]},
//!  "uncertainty": uncertainty}   (optional, default none)
//! signal  = [segment, ...]   (increasing starts, at most MAX_SEGMENTS)
//! segment = {"start": s, "poly": [c0, c1, c2], "sin": [A, ω, φ], "exp": [B, k, c]}   (poly/sin/exp default 0)
//! ```
//!
//! A segment is `c0 + c1 t + c2 t² + A sin(ω t + φ) + B exp(k t + c)` from `start` on (`t` is absolute time).
//!
//! ```text
//! uncertainty = {"quadratic_drag": [3] | c, "parasitic_drag": [3] | c,     (N/(m/s)², default 0)
//!                "ground_effect": {"gain": k, "height": h},                  (default k = 0, h = 0.1 m)
//!                "rotor_loss": {"time": s, "rotor": 0..3, "fraction": f},   (default 0, 0, 0)
//!                "payload": {"time": s, "mass_fraction": f}}                 (default 0, 0)
//! ```
//!
//! Every key of `uncertainty` and of its tables is optional (the core's defaults: no uncertainty); the
//! formulas are `nnftsmc_core::uncertainty`'s.

use crate::convert::{self, dict, disturbance_kind, required, vec3};
use crate::errors::{invalid, IntoPyResult};
use nnftsmc_core::scenario::{self, DisturbanceProfile, Scenario};
use nnftsmc_core::state::State;
use nnftsmc_core::trajectory::{Segment, Signal, Trajectory, MAX_SEGMENTS};
use nnftsmc_core::uncertainty::Uncertainty;
use nnftsmc_core::{Real, Vec3};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

const SCENARIO_KEYS: [&str; 9] = [
    "duration",
    "mass_error",
    "inertia_error",
    "setpoint",
    "steady_state_window",
    "initial",
    "reference",
    "disturbance",
    "uncertainty",
];
const AXES: [&str; 3] = ["x", "y", "z"];

fn triple(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[Real; 3]> {
    let v = vec3(obj, name)?;
    Ok([v.x, v.y, v.z])
}

fn segment(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Segment> {
    let d = dict(obj, what, &["start", "poly", "sin", "exp"])?;
    let part = |key: &str| -> PyResult<[Real; 3]> {
        match d.get_item(key)? {
            Some(v) => triple(&v, &format!("{what}.{key}")),
            None => Ok([0.0; 3]),
        }
    };
    let [sin_amplitude, sin_frequency, sin_phase] = part("sin")?;
    let [exp_amplitude, exp_rate, exp_shift] = part("exp")?;
    Ok(Segment {
        start: convert::real(&required(obj, "start", what)?, &format!("{what}.start"))?,
        poly: part("poly")?,
        sin_amplitude,
        sin_frequency,
        sin_phase,
        exp_amplitude,
        exp_rate,
        exp_shift,
    })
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

/// Where a key of the `uncertainty` layout lives in [`Uncertainty`].
enum Slot<'a> {
    /// Three numbers, or one for the three axes.
    Vector(&'a mut Vec3),
    /// A number.
    Number(&'a mut Real),
    /// A rotor index.
    Rotor(&'a mut usize),
}

/// The `uncertainty` layout (above) as `(table, key, slot in u)`, `table` empty for the top level's own keys,
/// in the layout's order: the one list [`uncertainty`] reads and [`uncertainty_to_py`] writes.
fn uncertainty_layout(u: &mut Uncertainty) -> [(&'static str, &'static str, Slot<'_>); 9] {
    let (ground, loss, payload) = (&mut u.ground_effect, &mut u.rotor_loss, &mut u.payload);
    [
        ("", "quadratic_drag", Slot::Vector(&mut u.quadratic_drag)),
        ("", "parasitic_drag", Slot::Vector(&mut u.parasitic_drag)),
        ("ground_effect", "gain", Slot::Number(&mut ground.gain)),
        ("ground_effect", "height", Slot::Number(&mut ground.height)),
        ("rotor_loss", "time", Slot::Number(&mut loss.time)),
        ("rotor_loss", "rotor", Slot::Rotor(&mut loss.rotor)),
        ("rotor_loss", "fraction", Slot::Number(&mut loss.fraction)),
        ("payload", "time", Slot::Number(&mut payload.time)),
        (
            "payload",
            "mass_fraction",
            Slot::Number(&mut payload.mass_fraction),
        ),
    ]
}

/// The keys of `uncertainty` (`table` empty) or of its table `table`, in order.
fn uncertainty_keys(table: &str) -> Vec<&'static str> {
    let mut keys = Vec::new();
    for (t, key, _) in uncertainty_layout(&mut Uncertainty::default()) {
        let k = if table.is_empty() && !t.is_empty() {
            t
        } else if t == table {
            key
        } else {
            continue;
        };
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys
}

/// The optional `uncertainty` dict (layout above); absent keys keep the core's defaults. Values are
/// validated with the scenario.
fn uncertainty(obj: &Bound<'_, PyAny>) -> PyResult<Uncertainty> {
    dict(obj, "uncertainty", &uncertainty_keys(""))?;
    let mut u = Uncertainty::default();
    let mut checked = "";
    for (table, key, slot) in uncertainty_layout(&mut u) {
        let holder = if table.is_empty() {
            Some(obj.clone())
        } else {
            convert::field(obj, table)?
        };
        let Some(holder) = holder else {
            continue;
        };
        let what = match table {
            "" => "uncertainty".to_string(),
            t => format!("uncertainty.{t}"),
        };
        if table != checked {
            dict(&holder, &what, &uncertainty_keys(table))?;
            checked = table;
        }
        let Some(v) = convert::field(&holder, key)? else {
            continue;
        };
        let name = format!("{what}.{key}");
        match slot {
            Slot::Vector(x) => *x = broadcast3(&v, &name)?,
            Slot::Number(x) => *x = convert::real(&v, &name)?,
            Slot::Rotor(x) => *x = rotor_index(&v, &name)?,
        }
    }
    Ok(u)
}

/// `u` in the layout above, every key present.
fn uncertainty_to_py<'py>(py: Python<'py>, u: &Uncertainty) -> PyResult<Bound<'py, PyDict>> {
    let mut u = *u;
    let d = PyDict::new(py);
    for (table, key, slot) in uncertainty_layout(&mut u) {
        let target = match table {
            "" => d.clone(),
            t => match d.get_item(t)? {
                Some(sub) => sub.cast_into::<PyDict>()?,
                None => {
                    let sub = PyDict::new(py);
                    d.set_item(t, &sub)?;
                    sub
                }
            },
        };
        match slot {
            Slot::Vector(v) => target.set_item(key, v.as_slice().to_vec())?,
            Slot::Number(x) => target.set_item(key, *x)?,
            Slot::Rotor(r) => target.set_item(key, *r)?,
        }
    }
    Ok(d)
}

/// A core scenario from the dict layout above, validated.
pub(crate) fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    dict(obj, "scenario", &SCENARIO_KEYS)?;
    let get = |key: &str| required(obj, key, "scenario");
    let initial = get("initial")?;
    dict(
        &initial,
        "initial",
        &["position", "velocity", "attitude", "attitude_rate"],
    )?;
    let init = |key: &str| {
        vec3(
            &required(&initial, key, "initial")?,
            &format!("initial.{key}"),
        )
    };
    let reference = get("reference")?;
    dict(&reference, "reference", &["x", "y", "z", "yaw"])?;
    let sig = |key: &str| {
        signal(
            &required(&reference, key, "reference")?,
            &format!("reference.{key}"),
        )
    };
    let dist = get("disturbance")?;
    dict(&dist, "disturbance", &["kind", "linear", "angular"])?;
    let s = Scenario {
        duration: convert::real(&get("duration")?, "duration")?,
        mass_error: convert::real(&get("mass_error")?, "mass_error")?,
        inertia_error: vec3(&get("inertia_error")?, "inertia_error")?,
        initial: State {
            position: init("position")?,
            velocity: init("velocity")?,
            attitude: init("attitude")?,
            attitude_rate: init("attitude_rate")?,
        },
        trajectory: Trajectory {
            x: sig("x")?,
            y: sig("y")?,
            z: sig("z")?,
            yaw: sig("yaw")?,
        },
        disturbance: DisturbanceProfile {
            kind: disturbance_kind(&required(&dist, "kind", "disturbance")?, "disturbance.kind")?,
            linear: signals3(
                &required(&dist, "linear", "disturbance")?,
                "disturbance.linear",
            )?,
            angular: signals3(
                &required(&dist, "angular", "disturbance")?,
                "disturbance.angular",
            )?,
        },
        setpoint: get("setpoint")?
            .extract()
            .map_err(|_| invalid("setpoint", "setpoint: expected a bool"))?,
        steady_state_window: convert::real(&get("steady_state_window")?, "steady_state_window")?,
        uncertainty: convert::field(obj, "uncertainty")?
            .map(|u| uncertainty(&u))
            .transpose()?
            .unwrap_or_default(),
    };
    s.validate().py()?;
    Ok(s)
}

fn segment_to_py<'py>(py: Python<'py>, s: &Segment) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("start", s.start)?;
    d.set_item("poly", s.poly.to_vec())?;
    d.set_item("sin", vec![s.sin_amplitude, s.sin_frequency, s.sin_phase])?;
    d.set_item("exp", vec![s.exp_amplitude, s.exp_rate, s.exp_shift])?;
    Ok(d)
}

fn signal_to_py<'py>(py: Python<'py>, s: &Signal) -> PyResult<Bound<'py, PyList>> {
    let items = s
        .segments()
        .iter()
        .map(|seg| segment_to_py(py, seg))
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

/// The dict layout of a core scenario.
pub(crate) fn to_py<'py>(py: Python<'py>, s: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    let v = |v: &nnftsmc_core::Vec3| v.as_slice().to_vec();
    let initial = PyDict::new(py);
    initial.set_item("position", v(&s.initial.position))?;
    initial.set_item("velocity", v(&s.initial.velocity))?;
    initial.set_item("attitude", v(&s.initial.attitude))?;
    initial.set_item("attitude_rate", v(&s.initial.attitude_rate))?;
    let reference = PyDict::new(py);
    for (key, sig) in AXES.iter().chain(&["yaw"]).zip([
        &s.trajectory.x,
        &s.trajectory.y,
        &s.trajectory.z,
        &s.trajectory.yaw,
    ]) {
        reference.set_item(*key, signal_to_py(py, sig)?)?;
    }
    let dist = PyDict::new(py);
    dist.set_item("kind", convert::disturbance_kind_name(s.disturbance.kind))?;
    dist.set_item("linear", signals3_to_py(py, &s.disturbance.linear)?)?;
    dist.set_item("angular", signals3_to_py(py, &s.disturbance.angular)?)?;
    let d = PyDict::new(py);
    d.set_item("duration", s.duration)?;
    d.set_item("mass_error", s.mass_error)?;
    d.set_item("inertia_error", v(&s.inertia_error))?;
    d.set_item("setpoint", s.setpoint)?;
    d.set_item("steady_state_window", s.steady_state_window)?;
    d.set_item("initial", initial)?;
    d.set_item("reference", reference)?;
    d.set_item("disturbance", dist)?;
    d.set_item("uncertainty", uncertainty_to_py(py, &s.uncertainty)?)?;
    Ok(d)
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
    let d = PyDict::new(py);
    d.set_item("position", convert::rows3(py, p)?)?;
    d.set_item("velocity", convert::rows3(py, v)?)?;
    d.set_item("acceleration", convert::rows3(py, a)?)?;
    d.set_item("yaw", PyArray1::from_vec(py, yaw))?;
    d.set_item("yaw_rate", PyArray1::from_vec(py, yaw_rate))?;
    d.set_item("yaw_acceleration", PyArray1::from_vec(py, yaw_acc))?;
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
    let d = PyDict::new(py);
    d.set_item("kind", convert::disturbance_kind_name(s.disturbance.kind))?;
    d.set_item("linear", convert::rows3(py, linear)?)?;
    d.set_item("angular", convert::rows3(py, angular)?)?;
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
