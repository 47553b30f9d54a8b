//! `QuadrotorParams`: the core's parameter set, immutable on the Python side.

use crate::convert::vec3;
use crate::errors::{invalid, IntoPyResult};
use nnftsmc_core::params::{Frame, Preset, QuadrotorParams};
use nnftsmc_core::{math, Real, Vec3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// Physical parameters of a four-rotor vehicle, `frame` `"plus"` (the default) or `"x"` (SI units). Immutable; `replace(**changes)` makes a
/// modified copy. `mass` [kg] and `inertia` `(Ix, Iy, Iz)` [kg m²] are required, every other field defaults
/// to Set A (SPEC §1.4); `rotor_speed_max` defaults to `√3 ω_hover` of the given mass (total thrust three
/// times the weight).
#[pyclass(
    name = "QuadrotorParams",
    module = "nnftsmc._nnftsmc",
    frozen,
    eq,
    skip_from_py_object
)]
#[derive(Clone, PartialEq)]
pub(crate) struct PyQuadrotorParams {
    pub(crate) inner: QuadrotorParams,
}

const FIELDS: [&str; 14] = [
    "mass",
    "inertia",
    "arm_length",
    "frame",
    "rotor_inertia",
    "thrust_coefficient",
    "drag_coefficient",
    "angular_drag_quadratic",
    "angular_drag_linear",
    "translational_drag",
    "gravity",
    "motor_time_constant",
    "rotor_speed_min",
    "rotor_speed_max",
];

fn tuple3(v: &Vec3) -> (Real, Real, Real) {
    (v.x, v.y, v.z)
}

impl PyQuadrotorParams {
    /// Writes `value` into the field `key` of `p`.
    fn set(p: &mut QuadrotorParams, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let scalar = |v: &Bound<'_, PyAny>| crate::convert::real(v, key);
        match key {
            "mass" => p.mass = scalar(value)?,
            "inertia" => p.inertia = vec3(value, key)?,
            "arm_length" => p.arm_length = scalar(value)?,
            "frame" => {
                let name: String = value.extract().map_err(|_| {
                    invalid(
                        "frame",
                        format_args!("frame: expected \"plus\" or \"x\", got {value}"),
                    )
                })?;
                p.frame = Frame::from_name(&name).map_err(|_| {
                    invalid(
                        "frame",
                        format_args!("frame: expected \"plus\" or \"x\", got {name:?}"),
                    )
                })?;
            }
            "rotor_inertia" => p.rotor_inertia = scalar(value)?,
            "thrust_coefficient" => p.thrust_coefficient = scalar(value)?,
            "drag_coefficient" => p.drag_coefficient = scalar(value)?,
            "angular_drag_quadratic" => p.angular_drag_quadratic = vec3(value, key)?,
            "angular_drag_linear" => p.angular_drag_linear = vec3(value, key)?,
            "translational_drag" => p.translational_drag = vec3(value, key)?,
            "gravity" => p.gravity = scalar(value)?,
            "motor_time_constant" => p.motor_time_constant = scalar(value)?,
            "rotor_speed_min" => p.rotor_speed_min = scalar(value)?,
            "rotor_speed_max" => p.rotor_speed_max = scalar(value)?,
            _ => {
                return Err(invalid(
                    key,
                    format_args!(
                        "QuadrotorParams has no field {key:?} (fields: {})",
                        FIELDS.join(", ")
                    ),
                ))
            }
        }
        Ok(())
    }

    /// `base` with the fields in `changes`, validated. When `rescale_rotor_limit` and `rotor_speed_max` is not
    /// among the changes, it follows the new hover speed (`√3 ω_hover`).
    fn build(
        base: QuadrotorParams,
        changes: Option<&Bound<'_, PyDict>>,
        rescale_rotor_limit: bool,
    ) -> PyResult<Self> {
        let mut p = base;
        let mut max_given = false;
        if let Some(changes) = changes {
            for (key, value) in changes.iter() {
                let key: String = key.extract()?;
                max_given |= key == "rotor_speed_max";
                Self::set(&mut p, &key, &value)?;
            }
        }
        if rescale_rotor_limit && !max_given {
            // Only meaningful for valid values; validate() below reports the offending field otherwise.
            let hover = p.hover_rotor_speed();
            if hover.is_finite() {
                p.rotor_speed_max = math::sqrt(3.0) * hover;
            }
        }
        p.validate().py()?;
        Ok(Self { inner: p })
    }
}

#[pymethods]
impl PyQuadrotorParams {
    #[new]
    #[pyo3(signature = (*, mass, inertia, **rest))]
    fn new(
        mass: &Bound<'_, PyAny>,
        inertia: &Bound<'_, PyAny>,
        rest: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let changes = PyDict::new(mass.py());
        changes.set_item("mass", mass)?;
        changes.set_item("inertia", inertia)?;
        if let Some(rest) = rest {
            changes.update(rest.as_mapping())?;
        }
        Self::build(QuadrotorParams::preset(Preset::A), Some(&changes), true)
    }

    /// One of the named sets of SPEC §1.4: `"A"` (default, Derafa/Bouabdallah), `"B"` (Labbadi 2020) or
    /// `"C"` (Xiong/Zheng family).
    #[staticmethod]
    #[pyo3(signature = (name = "A"))]
    fn preset(name: &str) -> PyResult<Self> {
        let preset = match name {
            "A" | "a" => Preset::A,
            "B" | "b" => Preset::B,
            "C" | "c" => Preset::C,
            _ => {
                return Err(invalid(
                    "preset",
                    format_args!("unknown preset {name:?} (known: A, B, C)"),
                ))
            }
        };
        Ok(Self {
            inner: QuadrotorParams::preset(preset),
        })
    }

    /// A copy with some fields changed (same names as the constructor's keywords), validated.
    /// `rotor_speed_max` is kept as it is unless given.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::build(self.inner, changes, false)
    }

    /// The true plant's parameters: `m = m0 (1 + mass_error)`, `J = J0 (1 + inertia_error)` (one relative
    /// error for the three axes, or three).
    fn with_uncertainty(
        &self,
        mass_error: Real,
        inertia_error: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let values = crate::convert::numbers(inertia_error, "inertia_error")?;
        let e = match values[..] {
            [v] => Vec3::repeat(v),
            [x, y, z] => Vec3::new(x, y, z),
            _ => {
                return Err(invalid(
                    "inertia_error",
                    "inertia_error: expected one number or three",
                ))
            }
        };
        Ok(Self {
            inner: self.inner.with_uncertainty(mass_error, e).py()?,
        })
    }

    /// What the rotors can give (the core's `mixer::Authority`): `thrust_min`, `thrust_max` [N] and `torque`
    /// `(τφ, τθ, τψ)` [N m], each axis alone at the hover thrust. Raises `ParameterError` naming
    /// `rotor_speed_max` (or `rotor_speed_min`) when the rotors cannot hover.
    fn authority<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let a = nnftsmc_core::mixer::Authority::new(&self.inner).py()?;
        let d = PyDict::new(py);
        d.set_item("thrust_min", a.thrust_min)?;
        d.set_item("thrust_max", a.thrust_max)?;
        d.set_item("torque", tuple3(&a.torque))?;
        Ok(d)
    }

    /// Every field as a dict (vectors as tuples), suitable for `QuadrotorParams(**d)`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let p = &self.inner;
        d.set_item("mass", p.mass)?;
        d.set_item("inertia", tuple3(&p.inertia))?;
        d.set_item("arm_length", p.arm_length)?;
        d.set_item("frame", p.frame.name())?;
        d.set_item("rotor_inertia", p.rotor_inertia)?;
        d.set_item("thrust_coefficient", p.thrust_coefficient)?;
        d.set_item("drag_coefficient", p.drag_coefficient)?;
        d.set_item("angular_drag_quadratic", tuple3(&p.angular_drag_quadratic))?;
        d.set_item("angular_drag_linear", tuple3(&p.angular_drag_linear))?;
        d.set_item("translational_drag", tuple3(&p.translational_drag))?;
        d.set_item("gravity", p.gravity)?;
        d.set_item("motor_time_constant", p.motor_time_constant)?;
        d.set_item("rotor_speed_min", p.rotor_speed_min)?;
        d.set_item("rotor_speed_max", p.rotor_speed_max)?;
        Ok(d)
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(py), self.to_dict(py)?))
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "QuadrotorParams(mass={:?}, inertia=({:?}, {:?}, {:?}), arm_length={:?}, rotor_speed_max={:?})",
            p.mass, p.inertia.x, p.inertia.y, p.inertia.z, p.arm_length, p.rotor_speed_max
        )
    }

    /// Mass `m` [kg].
    #[getter]
    fn mass(&self) -> Real {
        self.inner.mass
    }
    /// `(Ix, Iy, Iz)` [kg m²].
    #[getter]
    fn inertia(&self) -> (Real, Real, Real) {
        tuple3(&self.inner.inertia)
    }
    /// Arm length `l` [m].
    #[getter]
    fn arm_length(&self) -> Real {
        self.inner.arm_length
    }
    /// Rotor inertia `Jr` [kg m²].
    /// `"plus"` or `"x"`.
    #[getter]
    fn frame(&self) -> &'static str {
        self.inner.frame.name()
    }

    #[getter]
    fn rotor_inertia(&self) -> Real {
        self.inner.rotor_inertia
    }
    /// Thrust coefficient `b` [N s²].
    #[getter]
    fn thrust_coefficient(&self) -> Real {
        self.inner.thrust_coefficient
    }
    /// Yaw-moment coefficient `d` [N m s²].
    #[getter]
    fn drag_coefficient(&self) -> Real {
        self.inner.drag_coefficient
    }
    /// Quadratic rotational friction `Kfa` per axis [N m s²].
    #[getter]
    fn angular_drag_quadratic(&self) -> (Real, Real, Real) {
        tuple3(&self.inner.angular_drag_quadratic)
    }
    /// Linear rotational friction per axis [N m s].
    #[getter]
    fn angular_drag_linear(&self) -> (Real, Real, Real) {
        tuple3(&self.inner.angular_drag_linear)
    }
    /// Translational drag `Kft` per axis [N s/m].
    #[getter]
    fn translational_drag(&self) -> (Real, Real, Real) {
        tuple3(&self.inner.translational_drag)
    }
    /// Gravity `g` [m/s²].
    #[getter]
    fn gravity(&self) -> Real {
        self.inner.gravity
    }
    /// Motor time constant `τ_m` [s] (rigid-body plant).
    #[getter]
    fn motor_time_constant(&self) -> Real {
        self.inner.motor_time_constant
    }
    /// Lowest rotor speed [rad/s] (rigid-body plant).
    #[getter]
    fn rotor_speed_min(&self) -> Real {
        self.inner.rotor_speed_min
    }
    /// Highest rotor speed [rad/s] (rigid-body plant).
    #[getter]
    fn rotor_speed_max(&self) -> Real {
        self.inner.rotor_speed_max
    }
    /// Hover thrust `m g` [N].
    #[getter]
    fn hover_thrust(&self) -> Real {
        self.inner.hover_thrust()
    }
    /// Rotor speed that carries the weight, `√(m g / 4b)` [rad/s].
    #[getter]
    fn hover_rotor_speed(&self) -> Real {
        self.inner.hover_rotor_speed()
    }
}

/// The nominal parameters from an optional `QuadrotorParams` argument (Set A when `None`).
pub(crate) fn nominal(params: Option<PyRef<'_, PyQuadrotorParams>>) -> QuadrotorParams {
    params.map(|p| p.inner).unwrap_or_default()
}
