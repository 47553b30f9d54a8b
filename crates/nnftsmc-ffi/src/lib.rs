//! # nnftsmc-ffi: the flight law through a C ABI
//!
//! A flight stack written in C or C++ (the Crazyflie's `controllerOutOfTree`, a PX4 module) drives
//! `nnftsmc-core` through this crate: built as a static library (`libnnftsmc_ffi.a`) or a shared one, with
//! the header `include/nnftsmc.h` generated from this file by cbindgen and committed (the test
//! `tests/header.rs` fails when it is stale). See `docs/EMBEDDING.md` for the adapters.
//!
//! The contract:
//! - **No allocation.** A controller ([`NnftsmcController`]) and a plant ([`NnftsmcPlant`]) live in buffers
//!   the caller provides: `NNFTSMC_CONTROLLER_SIZE` / `NNFTSMC_CONTROLLER_ALIGN` (an upper bound on every
//!   supported target, checked at compile time; [`nnftsmc_controller_size`] gives the exact size of this
//!   build), and the same for the plant. `NNFTSMC_CONTROLLER_BUFFER(name)` declares one.
//! - **Every failure is a returned [`NnftsmcStatus`]**, and when the caller passes an [`NnftsmcError`] the
//!   message naming the argument (`"rate must be positive, got 0"`, `"key: unknown gain \"k9\""`,
//!   `"buffer: 512 bytes given, 4024 needed"`). [`nnftsmc_status_message`] names a code.
//! - **No panic crosses the boundary.** Everything a step could fail on (null pointers, non-finite inputs,
//!   time going backwards) is checked before the core is called, and the core is infallible once its
//!   parameters are validated; an `extern "C"` function that panicked anyway would abort, never unwind into C.
//! - **The numbers are the core's, bit for bit**: a step is `Controller::update` on the same values
//!   (`tests/bit_identical.rs`, and the C program `tests/c/fly.c` against `examples/fly_reference.rs`).
//!
//! The controller is built by the flight rule ([`nnftsmc_core::flight`]: `for_vehicle(params, rate)`) for
//! one of the kinds that have one (`"nn-nftsmc"`, `"nn-nftsmc-st"`, `"nftsmc"`, `"gftsmc"`); gains are set by
//! the core's [`nnftsmc_core::Tunable`] keys (`"position.k1"`, `"attitude.observer.r"`, ...), which rebuilds
//! (and so resets) the law.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

use core::ffi::{c_char, c_void, CStr};
use core::fmt::{self, Write};
use core::mem::{align_of, size_of};
use core::ptr;

use nnftsmc_core::mixer::Mixer;
use nnftsmc_core::plant::RigidBodyPlant;
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind, FLIGHT_RULED_NAMES};
use nnftsmc_core::{
    Command, ControlOutput, Controller, Disturbance, Error, Frame, LoopDiagnostics, Plant, Preset,
    QuadrotorParams, Reference, State, Tunable, Vec3,
};

/// The scalar type of this build (`double`; `float` with the `f32` feature and `NNFTSMC_F32`).
#[cfg(not(feature = "f32"))]
pub type NnftsmcReal = f64;
/// The scalar type of this build (`double`; `float` with the `f32` feature and `NNFTSMC_F32`).
#[cfg(feature = "f32")]
pub type NnftsmcReal = f32;

// `NnftsmcReal` is the core's `NnftsmcReal`: this only compiles when they are the same type.
const _: fn(nnftsmc_core::Real) -> NnftsmcReal = |x| x;

/// Version of this ABI; bumped whenever a struct or a signature changes.
pub const NNFTSMC_ABI_VERSION: u32 = 1;

/// Capacity of [`NnftsmcError::message`], the terminating NUL included.
pub const NNFTSMC_MESSAGE_CAPACITY: usize = 160;

/// Bytes a controller buffer needs, on every supported target (`double` build).
#[cfg(not(feature = "f32"))]
pub const NNFTSMC_CONTROLLER_SIZE: usize = 4608;
/// Bytes a controller buffer needs, on every supported target (`float` build).
#[cfg(feature = "f32")]
pub const NNFTSMC_CONTROLLER_SIZE: usize = 2304;
/// Alignment a controller buffer needs (bytes).
pub const NNFTSMC_CONTROLLER_ALIGN: usize = 8;
/// Bytes a plant buffer needs, on every supported target (`double` build).
#[cfg(not(feature = "f32"))]
pub const NNFTSMC_PLANT_SIZE: usize = 1024;
/// Bytes a plant buffer needs, on every supported target (`float` build).
#[cfg(feature = "f32")]
pub const NNFTSMC_PLANT_SIZE: usize = 512;
/// Alignment a plant buffer needs (bytes).
pub const NNFTSMC_PLANT_ALIGN: usize = 8;

/// Parameter set A (Derafa/Bouabdallah, the default) for [`nnftsmc_vehicle_preset`].
pub const NNFTSMC_PRESET_A: u32 = 0;
/// Parameter set B (Labbadi 2020).
pub const NNFTSMC_PRESET_B: u32 = 1;
/// Parameter set C (Xiong/Zheng).
pub const NNFTSMC_PRESET_C: u32 = 2;
/// [`NnftsmcVehicle::frame`]: rotors on the body axes (front, right, rear, left).
pub const NNFTSMC_FRAME_PLUS: u32 = 0;
/// [`NnftsmcVehicle::frame`]: rotors on the diagonals (front-left, front-right, rear-right, rear-left).
pub const NNFTSMC_FRAME_X: u32 = 1;

/// What every function returns.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NnftsmcStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument is null (the message names it).
    NullPointer = 1,
    /// The buffer is smaller than the object it must hold.
    BufferTooSmall = 2,
    /// The buffer is not aligned to `NNFTSMC_CONTROLLER_ALIGN` / `NNFTSMC_PLANT_ALIGN`.
    BadAlignment = 3,
    /// The handle is not an initialised controller (or plant).
    NotInitialised = 4,
    /// A value is NaN or infinite (the message names it).
    NotFinite = 5,
    /// A value breaks a rule of the core's validation (the message names the parameter and the rule).
    InvalidParameter = 6,
    /// A gain key the controller does not have.
    UnknownKey = 7,
    /// A controller kind, preset or frame that does not exist (or has no flight rule).
    UnknownName = 8,
    /// A string argument is not valid UTF-8.
    BadString = 9,
    /// The law produced a non-finite command (it diverged): the step ran, its command is withheld; reset it.
    Diverged = 10,
}

/// The failure of a call: its status and a message naming the argument (NUL-terminated, truncated to fit).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct NnftsmcError {
    /// The status the call returned.
    pub code: NnftsmcStatus,
    /// What went wrong, naming the argument; empty after a success.
    pub message: [c_char; NNFTSMC_MESSAGE_CAPACITY],
}

/// Physical parameters of the vehicle (the core's `QuadrotorParams`, SI units).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NnftsmcVehicle {
    /// Mass (kg).
    pub mass: NnftsmcReal,
    /// Principal moments of inertia `(Ix, Iy, Iz)` [kg m²].
    pub inertia: [NnftsmcReal; 3],
    /// Rotor to centre (m).
    pub arm_length: NnftsmcReal,
    /// `NNFTSMC_FRAME_PLUS` or `NNFTSMC_FRAME_X`.
    pub frame: u32,
    /// Rotor inertia [kg m²].
    pub rotor_inertia: NnftsmcReal,
    /// Rotor thrust `b ω²` [N s²].
    pub thrust_coefficient: NnftsmcReal,
    /// Rotor reaction torque `d ω²` [N m s²].
    pub drag_coefficient: NnftsmcReal,
    /// Quadratic rotational friction per axis [N m s²].
    pub angular_drag_quadratic: [NnftsmcReal; 3],
    /// Linear rotational friction per axis [N m s].
    pub angular_drag_linear: [NnftsmcReal; 3],
    /// Translational drag per axis [N s/m].
    pub translational_drag: [NnftsmcReal; 3],
    /// Gravity [m/s²].
    pub gravity: NnftsmcReal,
    /// Motor time constant (s).
    pub motor_time_constant: NnftsmcReal,
    /// Lowest rotor speed [rad/s].
    pub rotor_speed_min: NnftsmcReal,
    /// Highest rotor speed [rad/s].
    pub rotor_speed_max: NnftsmcReal,
}

/// The measured state: world frame, z up; ZYX Euler angles and their rates (not body rates).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NnftsmcState {
    /// `(x, y, z)` (m).
    pub position: [NnftsmcReal; 3],
    /// `(ẋ, ẏ, ż)` [m/s].
    pub velocity: [NnftsmcReal; 3],
    /// `(φ, θ, ψ)` (rad).
    pub attitude: [NnftsmcReal; 3],
    /// `(φ̇, θ̇, ψ̇)` [rad/s].
    pub attitude_rate: [NnftsmcReal; 3],
}

/// The reference at one instant.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NnftsmcReference {
    /// `(x_d, y_d, z_d)` (m).
    pub position: [NnftsmcReal; 3],
    /// Its derivative [m/s].
    pub velocity: [NnftsmcReal; 3],
    /// Its second derivative [m/s²].
    pub acceleration: [NnftsmcReal; 3],
    /// `ψ_d` (rad).
    pub yaw: NnftsmcReal,
    /// `ψ̇_d` [rad/s].
    pub yaw_rate: NnftsmcReal,
    /// `ψ̈_d` [rad/s²].
    pub yaw_acceleration: NnftsmcReal,
}

/// Total thrust and body torques.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NnftsmcCommand {
    /// Total thrust along body z (N).
    pub thrust: NnftsmcReal,
    /// `(τφ, τθ, τψ)` [N m].
    pub torque: [NnftsmcReal; 3],
}

/// Rotor speed commands from the nominal vehicle's allocation with priorities.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NnftsmcRotors {
    /// `(ω1, ω2, ω3, ω4)` [rad/s] in the core's rotor numbering (docs of `nnftsmc_core::mixer`).
    pub speeds: [NnftsmcReal; 4],
    /// The rotors could not realise the command exactly (the controller has been told).
    pub saturated: bool,
}

/// One loop's terms, per channel.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NnftsmcLoopDiagnostics {
    /// Tracking error.
    pub error: [NnftsmcReal; 3],
    /// Sliding variable.
    pub s: [NnftsmcReal; 3],
    /// Equivalent-control part.
    pub equivalent: [NnftsmcReal; 3],
    /// Switching part.
    pub switching: [NnftsmcReal; 3],
    /// Network estimate.
    pub nn_estimate: [NnftsmcReal; 3],
    /// Observer estimate.
    pub observer_estimate: [NnftsmcReal; 3],
    /// Adaptive switching gain.
    pub eta_hat: [NnftsmcReal; 3],
    /// The loop's commanded acceleration.
    pub output: [NnftsmcReal; 3],
}

/// Everything the last step reported besides the command.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NnftsmcDiagnostics {
    /// Position loop.
    pub position: NnftsmcLoopDiagnostics,
    /// Attitude loop.
    pub attitude: NnftsmcLoopDiagnostics,
    /// Commanded attitude (rad).
    pub attitude_command: [NnftsmcReal; 3],
    /// Virtual control [m/s²].
    pub virtual_control: [NnftsmcReal; 3],
}

/// A controller in a caller's buffer (opaque).
pub struct NnftsmcController {
    _private: [u8; 0],
}

/// A simulated rigid-body plant in a caller's buffer (opaque): the core's 6-DOF model, for tests and SITL.
pub struct NnftsmcPlant {
    _private: [u8; 0],
}

const CONTROLLER_MAGIC: u32 = 0x4e4e_4331; // "NNC1"
const PLANT_MAGIC: u32 = 0x4e4e_5031; // "NNP1"

#[repr(C)]
struct ControllerSlot {
    magic: u32,
    nominal: QuadrotorParams,
    gains: AnyGains,
    mixer: Mixer,
    controller: AnyController,
    last_t: Option<NnftsmcReal>,
    output: ControlOutput,
}

#[repr(C)]
struct PlantSlot {
    magic: u32,
    plant: RigidBodyPlant,
}

/// What a handle points to: its opaque C type, the magic word its init function writes first and the
/// argument name its checks report.
trait Slot {
    type Handle;
    const MAGIC: u32;
    const ARG: &'static str;
}

impl Slot for ControllerSlot {
    type Handle = NnftsmcController;
    const MAGIC: u32 = CONTROLLER_MAGIC;
    const ARG: &'static str = "controller";
}

impl Slot for PlantSlot {
    type Handle = NnftsmcPlant;
    const MAGIC: u32 = PLANT_MAGIC;
    const ARG: &'static str = "plant";
}

impl ControllerSlot {
    /// After a reset or new gains: no step yet, so the next one integrates nothing.
    fn restart(&mut self) {
        self.last_t = None;
        self.output = ControlOutput::default();
    }
}

const _: () = assert!(size_of::<ControllerSlot>() <= NNFTSMC_CONTROLLER_SIZE);
const _: () = assert!(align_of::<ControllerSlot>() <= NNFTSMC_CONTROLLER_ALIGN);
const _: () = assert!(size_of::<PlantSlot>() <= NNFTSMC_PLANT_SIZE);
const _: () = assert!(align_of::<PlantSlot>() <= NNFTSMC_PLANT_ALIGN);

/// A `fmt::Write` into a fixed C string buffer, truncating at a character boundary, always NUL-terminated.
struct Message<'a> {
    buf: &'a mut [c_char; NNFTSMC_MESSAGE_CAPACITY],
    len: usize,
}

impl Write for Message<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = NNFTSMC_MESSAGE_CAPACITY - 1 - self.len;
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        for (dst, &b) in self.buf[self.len..self.len + n]
            .iter_mut()
            .zip(s.as_bytes())
        {
            *dst = b as c_char;
        }
        self.len += n;
        self.buf[self.len] = 0;
        Ok(())
    }
}

/// Records `code` and the message in `err` (when not null) and returns `code`.
///
/// # Safety
/// `err` is null or valid for writes.
unsafe fn report(
    err: *mut NnftsmcError,
    code: NnftsmcStatus,
    args: fmt::Arguments,
) -> NnftsmcStatus {
    if let Some(err) = unsafe { err.as_mut() } {
        err.code = code;
        err.message[0] = 0;
        let mut m = Message {
            buf: &mut err.message,
            len: 0,
        };
        let _ = m.write_fmt(args);
    }
    code
}

/// `Ok`, with an empty message.
unsafe fn ok(err: *mut NnftsmcError) -> NnftsmcStatus {
    if let Some(err) = unsafe { err.as_mut() } {
        err.code = NnftsmcStatus::Ok;
        err.message[0] = 0;
    }
    NnftsmcStatus::Ok
}

/// A failure: status and message, carried to the boundary.
struct Fail<'a>(NnftsmcStatus, Failure<'a>);

enum Failure<'a> {
    Null(&'static str),
    Core(&'static str, Error),
    Small(&'static str, usize, usize),
    Align(&'static str, usize),
    NotInit(&'static str),
    Key(&'a str, Error),
    Text(&'static str, &'static str),
    /// The argument is not one of the comma-separated names.
    OneOf(&'static str, &'static str),
    Backwards(NnftsmcReal, NnftsmcReal),
}

impl fmt::Display for Failure<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Null(arg) => write!(f, "{arg} is a null pointer"),
            Failure::Core("", e) => write!(f, "{e}"),
            Failure::Core(arg, e) => write!(f, "{arg}: {e}"),
            Failure::Small(arg, given, needed) => {
                write!(f, "{arg}: {given} bytes given, {needed} needed")
            }
            Failure::Align(arg, align) => write!(f, "{arg} is not aligned to {align} bytes"),
            Failure::NotInit(arg) => write!(f, "{arg} was not initialised by its init function"),
            Failure::Key(key, e) => match e {
                Error::Unknown { .. } => write!(f, "key: unknown gain \"{key}\""),
                e => write!(f, "{e}"),
            },
            Failure::Text(arg, what) => write!(f, "{arg}: {what}"),
            Failure::OneOf(arg, names) => write!(f, "{arg}: one of {names}"),
            Failure::Backwards(t, last) => {
                write!(f, "t = {t} is before the previous step's t = {last}")
            }
        }
    }
}

/// The status for a core error.
fn status_of(e: &Error) -> NnftsmcStatus {
    match e {
        Error::NotFinite { .. } => NnftsmcStatus::NotFinite,
        Error::Unknown { name: "gain" } => NnftsmcStatus::UnknownKey,
        Error::Unknown { .. } => NnftsmcStatus::UnknownName,
        _ => NnftsmcStatus::InvalidParameter,
    }
}

impl Fail<'static> {
    /// The pointer argument `arg` is null.
    fn null(arg: &'static str) -> Self {
        Fail(NnftsmcStatus::NullPointer, Failure::Null(arg))
    }
}

fn core_failure(arg: &'static str, e: Error) -> Fail<'static> {
    Fail(status_of(&e), Failure::Core(arg, e))
}

type Outcome<'a, T> = core::result::Result<T, Fail<'a>>;

/// Runs `body` and turns its outcome into a status and `err`'s message.
///
/// # Safety
/// `err` is null or valid for writes.
unsafe fn boundary<'a>(
    err: *mut NnftsmcError,
    body: impl FnOnce() -> Outcome<'a, ()>,
) -> NnftsmcStatus {
    match body() {
        Ok(()) => unsafe { ok(err) },
        Err(Fail(code, why)) => unsafe { report(err, code, format_args!("{why}")) },
    }
}

/// `p` as a shared reference, or the null-pointer failure naming `arg`.
///
/// # Safety
/// `p` is null or valid for reads of a `T`.
unsafe fn input<'a, T>(p: *const T, arg: &'static str) -> Outcome<'static, &'a T> {
    unsafe { p.as_ref() }.ok_or(Fail::null(arg))
}

/// `p` as an exclusive reference, or the null-pointer failure naming `arg`.
///
/// # Safety
/// `p` is null or valid for writes of a `T`.
unsafe fn output<'a, T>(p: *mut T, arg: &'static str) -> Outcome<'static, &'a mut T> {
    unsafe { p.as_mut() }.ok_or(Fail::null(arg))
}

/// A NUL-terminated UTF-8 string argument.
///
/// # Safety
/// `p` is null or a NUL-terminated string.
unsafe fn text<'a>(p: *const c_char, arg: &'static str) -> Outcome<'static, &'a str> {
    if p.is_null() {
        return Err(Fail::null(arg));
    }
    unsafe { CStr::from_ptr(p) }.to_str().map_err(|_| {
        Fail(
            NnftsmcStatus::BadString,
            Failure::Text(arg, "not valid UTF-8"),
        )
    })
}

/// Checks that `buffer` can hold a `T` (null, size, alignment) and returns it typed.
fn place<T>(buffer: *mut c_void, size: usize, align: usize) -> Outcome<'static, *mut T> {
    if buffer.is_null() {
        return Err(Fail::null("buffer"));
    }
    if size < size_of::<T>() {
        return Err(Fail(
            NnftsmcStatus::BufferTooSmall,
            Failure::Small("buffer", size, size_of::<T>()),
        ));
    }
    if (buffer as usize) % align != 0 {
        return Err(Fail(
            NnftsmcStatus::BadAlignment,
            Failure::Align("buffer", align),
        ));
    }
    Ok(buffer.cast())
}

/// The slot behind a handle, after the null, alignment and initialisation checks.
///
/// # Safety
/// `handle` is null or points to at least `size_of::<S>()` readable bytes (a buffer given to an init
/// function); when its first word is `S::MAGIC`, it holds an `S` initialised by that init function.
unsafe fn slot<'a, S: Slot>(handle: *const S::Handle) -> Outcome<'static, &'a mut S> {
    let arg = S::ARG;
    if handle.is_null() {
        return Err(Fail::null(arg));
    }
    if (handle as usize) % align_of::<S>() != 0 {
        return Err(Fail(
            NnftsmcStatus::BadAlignment,
            Failure::Align(arg, align_of::<S>()),
        ));
    }
    // Every slot is `repr(C)` with its `u32` magic first.
    if unsafe { ptr::read(handle.cast::<u32>()) } != S::MAGIC {
        return Err(Fail(NnftsmcStatus::NotInitialised, Failure::NotInit(arg)));
    }
    Ok(unsafe { &mut *(handle as *mut S) })
}

fn vec3(v: &[NnftsmcReal; 3]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

fn array3(v: &Vec3) -> [NnftsmcReal; 3] {
    [v.x, v.y, v.z]
}

impl NnftsmcVehicle {
    fn from_params(p: &QuadrotorParams) -> Self {
        Self {
            mass: p.mass,
            inertia: array3(&p.inertia),
            arm_length: p.arm_length,
            frame: match p.frame {
                Frame::Plus => NNFTSMC_FRAME_PLUS,
                Frame::X => NNFTSMC_FRAME_X,
            },
            rotor_inertia: p.rotor_inertia,
            thrust_coefficient: p.thrust_coefficient,
            drag_coefficient: p.drag_coefficient,
            angular_drag_quadratic: array3(&p.angular_drag_quadratic),
            angular_drag_linear: array3(&p.angular_drag_linear),
            translational_drag: array3(&p.translational_drag),
            gravity: p.gravity,
            motor_time_constant: p.motor_time_constant,
            rotor_speed_min: p.rotor_speed_min,
            rotor_speed_max: p.rotor_speed_max,
        }
    }

    /// The core's parameters, validated; errors name `vehicle.<field>`.
    fn params(&self) -> Outcome<'static, QuadrotorParams> {
        let frame = match self.frame {
            NNFTSMC_FRAME_PLUS => Frame::Plus,
            NNFTSMC_FRAME_X => Frame::X,
            _ => {
                return Err(Fail(
                    NnftsmcStatus::UnknownName,
                    Failure::Text(
                        "vehicle.frame",
                        "NNFTSMC_FRAME_PLUS (0) or NNFTSMC_FRAME_X (1)",
                    ),
                ))
            }
        };
        let p = QuadrotorParams {
            mass: self.mass,
            inertia: vec3(&self.inertia),
            arm_length: self.arm_length,
            frame,
            rotor_inertia: self.rotor_inertia,
            thrust_coefficient: self.thrust_coefficient,
            drag_coefficient: self.drag_coefficient,
            angular_drag_quadratic: vec3(&self.angular_drag_quadratic),
            angular_drag_linear: vec3(&self.angular_drag_linear),
            translational_drag: vec3(&self.translational_drag),
            gravity: self.gravity,
            motor_time_constant: self.motor_time_constant,
            rotor_speed_min: self.rotor_speed_min,
            rotor_speed_max: self.rotor_speed_max,
        };
        p.validate().map_err(|e| core_failure("vehicle", e))?;
        Ok(p)
    }
}

/// A field of a C struct and the core's field it mirrors: `[NnftsmcReal; 3]` is a `Vec3`, a scalar itself.
trait Mirror {
    type Core;
    fn to_core(&self) -> Self::Core;
    fn from_core(core: &Self::Core) -> Self;
}

impl Mirror for [NnftsmcReal; 3] {
    type Core = Vec3;
    fn to_core(&self) -> Vec3 {
        vec3(self)
    }
    fn from_core(core: &Vec3) -> Self {
        array3(core)
    }
}

impl Mirror for NnftsmcReal {
    type Core = nnftsmc_core::Real;
    fn to_core(&self) -> Self {
        *self
    }
    fn from_core(core: &Self) -> Self {
        *core
    }
}

/// The conversions of a C struct whose fields mirror the core type's, each field named once:
/// `From<&$core> for $c` (`<-`: what the ABI hands out; Rust callers such as tests use it too) and, with
/// `<->`, `$c::to_core` (what the ABI takes in).
macro_rules! mirror {
    ($c:ident <- $core:ident { $($field:ident),+ $(,)? }) => {
        impl From<&$core> for $c {
            fn from(v: &$core) -> Self {
                Self {
                    $($field: Mirror::from_core(&v.$field)),+
                }
            }
        }
    };
    ($c:ident <-> $core:ident { $($field:ident),+ $(,)? }) => {
        mirror!($c <- $core { $($field),+ });

        impl $c {
            fn to_core(self) -> $core {
                $core {
                    $($field: Mirror::to_core(&self.$field)),+
                }
            }
        }
    };
}

mirror!(NnftsmcState <-> State { position, velocity, attitude, attitude_rate });
mirror!(NnftsmcReference <-> Reference {
    position, velocity, acceleration, yaw, yaw_rate, yaw_acceleration
});
mirror!(NnftsmcCommand <-> Command { thrust, torque });

mirror!(NnftsmcLoopDiagnostics <- LoopDiagnostics {
    error, s, equivalent, switching, nn_estimate, observer_estimate, eta_hat, output
});

/// [`NNFTSMC_ABI_VERSION`] of the library (compare with the header's).
#[no_mangle]
pub extern "C" fn nnftsmc_abi_version() -> u32 {
    NNFTSMC_ABI_VERSION
}

/// `sizeof(NnftsmcReal)` of the library: 8, or 4 for the `f32` build.
#[no_mangle]
pub extern "C" fn nnftsmc_real_size() -> usize {
    size_of::<NnftsmcReal>()
}

/// Exact bytes a controller needs in this build (at most `NNFTSMC_CONTROLLER_SIZE`).
#[no_mangle]
pub extern "C" fn nnftsmc_controller_size() -> usize {
    size_of::<ControllerSlot>()
}

/// Exact alignment a controller needs in this build (at most `NNFTSMC_CONTROLLER_ALIGN`).
#[no_mangle]
pub extern "C" fn nnftsmc_controller_align() -> usize {
    align_of::<ControllerSlot>()
}

/// Exact bytes a plant needs in this build (at most `NNFTSMC_PLANT_SIZE`).
#[no_mangle]
pub extern "C" fn nnftsmc_plant_size() -> usize {
    size_of::<PlantSlot>()
}

/// Exact alignment a plant needs in this build (at most `NNFTSMC_PLANT_ALIGN`).
#[no_mangle]
pub extern "C" fn nnftsmc_plant_align() -> usize {
    align_of::<PlantSlot>()
}

/// A static, NUL-terminated name of `code` (`"invalid parameter"`, ...); `"unknown status"` for others.
#[no_mangle]
pub extern "C" fn nnftsmc_status_message(code: i32) -> *const c_char {
    let s: &'static CStr = match code {
        0 => c"ok",
        1 => c"null pointer",
        2 => c"buffer too small",
        3 => c"buffer not aligned",
        4 => c"not initialised",
        5 => c"value not finite",
        6 => c"invalid parameter",
        7 => c"unknown gain key",
        8 => c"unknown name",
        9 => c"string not UTF-8",
        10 => c"command not finite (diverged)",
        _ => c"unknown status",
    };
    s.as_ptr()
}

/// Fills `out` with the parameter set `preset` (`NNFTSMC_PRESET_A`, `_B`, `_C`).
///
/// # Safety
/// `out` is null or valid for writes of an `NnftsmcVehicle`; `err` is null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_vehicle_preset(
    preset: u32,
    out: *mut NnftsmcVehicle,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let out = output(out, "out")?;
            let preset = match preset {
                NNFTSMC_PRESET_A => Preset::A,
                NNFTSMC_PRESET_B => Preset::B,
                NNFTSMC_PRESET_C => Preset::C,
                _ => {
                    return Err(Fail(
                        NnftsmcStatus::UnknownName,
                        Failure::Text("preset", "NNFTSMC_PRESET_A, _B or _C"),
                    ))
                }
            };
            *out = NnftsmcVehicle::from_params(&QuadrotorParams::preset(preset));
            Ok(())
        })
    }
}

/// Builds the controller `kind` (`"nn-nftsmc"`, `"nn-nftsmc-st"`, `"nftsmc"`, `"gftsmc"`) with the flight
/// rule's gains for `vehicle` (the nominal parameters) at `rate_hz`, in `buffer` (`size` bytes, aligned to
/// `NNFTSMC_CONTROLLER_ALIGN`), and stores the handle in `*out` (it is `buffer`). The buffer holds the
/// controller until it is initialised again; there is nothing to free.
///
/// # Safety
/// `buffer` is null or valid for writes of `size` bytes and not used otherwise while the controller lives;
/// `kind` is null or NUL-terminated; `vehicle` is null or valid; `out` and `err` are null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_init(
    buffer: *mut c_void,
    size: usize,
    kind: *const c_char,
    vehicle: *const NnftsmcVehicle,
    rate_hz: NnftsmcReal,
    out: *mut *mut NnftsmcController,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let out = output(out, "out")?;
            let target = place::<ControllerSlot>(buffer, size, NNFTSMC_CONTROLLER_ALIGN)?;
            let kind = text(kind, "kind")?;
            let nominal = input(vehicle, "vehicle")?.params()?;
            let kind = ControllerKind::from_name(kind)
                .ok()
                .filter(|&k| AnyGains::has_flight_rule(k))
                .ok_or(Fail(
                    NnftsmcStatus::UnknownName,
                    Failure::OneOf("kind", FLIGHT_RULED_NAMES),
                ))?;
            let gains =
                // the rule's errors name `rate` or a field of the vehicle
                AnyGains::for_vehicle(kind, &nominal, rate_hz).map_err(|e| {
                    core_failure(if e.parameter() == "rate" { "" } else { "vehicle" }, e)
                })?;
            let controller =
                AnyController::new(&nominal, &gains).map_err(|e| core_failure("", e))?;
            let mixer = Mixer::new(&nominal).map_err(|e| core_failure("vehicle", e))?;
            target.write(ControllerSlot {
                magic: CONTROLLER_MAGIC,
                nominal,
                gains,
                mixer,
                controller,
                last_t: None,
                output: ControlOutput::default(),
            });
            *out = target.cast();
            Ok(())
        })
    }
}

/// Sets the gain `key` (a `Tunable` key of the controller's gains, e.g. `"position.k1"`) to `values`
/// (`count` = 1, broadcast, or 3, per channel) and rebuilds the law with the new gains, which resets it (as
/// [`nnftsmc_controller_reset`]). On any error the controller is unchanged.
///
/// # Safety
/// `controller` is null or a handle from [`nnftsmc_controller_init`]; `key` is null or NUL-terminated;
/// `values` is null or valid for `count` reads; `err` is null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_set_gain(
    controller: *mut NnftsmcController,
    key: *const c_char,
    values: *const NnftsmcReal,
    count: usize,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let s = slot::<ControllerSlot>(controller)?;
            let key = text(key, "key")?;
            if values.is_null() {
                return Err(Fail::null("values"));
            }
            let values = core::slice::from_raw_parts(values, count);
            let mut gains = s.gains;
            gains
                .set(key, values)
                .map_err(|e| Fail(status_of(&e), Failure::Key(key, e)))?;
            let rebuilt =
                AnyController::new(&s.nominal, &gains).map_err(|e| core_failure("", e))?;
            s.gains = gains;
            s.controller = rebuilt;
            s.restart();
            Ok(())
        })
    }
}

/// Reads the gain `key` into `values` (room for 3) and its count (1 or 3) into `*count`.
///
/// # Safety
/// As [`nnftsmc_controller_set_gain`]; `values` is null or valid for 3 writes, `count` null or valid.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_get_gain(
    controller: *const NnftsmcController,
    key: *const c_char,
    values: *mut NnftsmcReal,
    count: *mut usize,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let s = slot::<ControllerSlot>(controller)?;
            let key = text(key, "key")?;
            let values = output(values.cast::<[NnftsmcReal; 3]>(), "values")?;
            let count = output(count, "count")?;
            let mut v = [0.0; 3];
            let n = s.gains.get(key, &mut v).ok_or(Fail(
                NnftsmcStatus::UnknownKey,
                Failure::Key(key, Error::Unknown { name: "gain" }),
            ))?;
            *values = v;
            *count = n;
            Ok(())
        })
    }
}

/// One control step at time `t` (s) (non-decreasing between steps; the first step after init or reset
/// integrates nothing): the measured `state` and the `reference` in, thrust and torques out. With this form
/// the caller's mixer tells the law about saturation ([`nnftsmc_controller_set_saturated`]).
///
/// # Safety
/// `controller` is null or a handle from [`nnftsmc_controller_init`]; `state`, `reference` are null or valid;
/// `command` and `err` are null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_step(
    controller: *mut NnftsmcController,
    t: NnftsmcReal,
    state: *const NnftsmcState,
    reference: *const NnftsmcReference,
    command: *mut NnftsmcCommand,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let out = output(command, "command")?;
            *out = NnftsmcCommand::from(&step(controller, t, state, reference)?);
            Ok(())
        })
    }
}

/// [`nnftsmc_controller_step`], then the rotor speeds that realise its command on the nominal vehicle (the
/// core's allocation with priorities); the law is told whether they saturated.
///
/// # Safety
/// As [`nnftsmc_controller_step`], with `rotors` for `command`.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_step_rotors(
    controller: *mut NnftsmcController,
    t: NnftsmcReal,
    state: *const NnftsmcState,
    reference: *const NnftsmcReference,
    rotors: *mut NnftsmcRotors,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let out = output(rotors, "rotors")?;
            let command = step(controller, t, state, reference)?;
            let s = slot::<ControllerSlot>(controller)?;
            let allocation = s.mixer.allocate(&command);
            s.controller.set_saturated(allocation.saturated);
            *out = NnftsmcRotors {
                speeds: allocation.speeds,
                saturated: allocation.saturated,
            };
            Ok(())
        })
    }
}

/// The checks and the core's step shared by both step functions.
unsafe fn step(
    controller: *mut NnftsmcController,
    t: NnftsmcReal,
    state: *const NnftsmcState,
    reference: *const NnftsmcReference,
) -> Outcome<'static, Command> {
    let s = unsafe { slot::<ControllerSlot>(controller) }?;
    let state = unsafe { input(state, "state") }?.to_core();
    let reference = unsafe { input(reference, "reference") }?.to_core();
    // One pass over the 25 inputs (`x * 0` is NaN exactly when `x` is not finite, and the sum of zeros
    // cannot overflow); the checks that name the argument run only when it finds something.
    if !all_finite(t, &state, &reference) {
        nnftsmc_core::error::finite("t", t).map_err(|e| core_failure("", e))?;
        state.validate().map_err(|e| core_failure("state", e))?;
        reference.validate().map_err(|e| core_failure("", e))?;
    }
    if let Some(last) = s.last_t {
        if t < last {
            return Err(Fail(
                NnftsmcStatus::InvalidParameter,
                Failure::Backwards(t, last),
            ));
        }
    }
    // written in place: the diagnostics stay in the slot, only the command is copied out
    s.output = s.controller.update(t, &state, &reference);
    s.last_t = Some(t);
    let command = s.output.command;
    if !command.is_finite() {
        return Err(Fail(
            NnftsmcStatus::Diverged,
            Failure::Text("command", "the law's command is not finite"),
        ));
    }
    Ok(command)
}

/// Whether `t`, every component of `state` and of `reference` are finite.
#[inline]
fn all_finite(t: NnftsmcReal, state: &State, reference: &Reference) -> bool {
    let vectors = [
        state.position,
        state.velocity,
        state.attitude,
        state.attitude_rate,
        reference.position,
        reference.velocity,
        reference.acceleration,
    ];
    let scalars = [
        t,
        reference.yaw,
        reference.yaw_rate,
        reference.yaw_acceleration,
    ];
    let zero = vectors
        .iter()
        .flat_map(|v| v.iter())
        .chain(&scalars)
        .fold(0.0, |acc, x| acc + x * 0.0);
    zero == 0.0
}

/// Tells the law whether the actuators saturated over the last step (adaptation freezes while they do).
///
/// # Safety
/// `controller` is null or a handle from [`nnftsmc_controller_init`]; `err` is null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_set_saturated(
    controller: *mut NnftsmcController,
    saturated: bool,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            slot::<ControllerSlot>(controller)?
                .controller
                .set_saturated(saturated);
            Ok(())
        })
    }
}

/// Forgets every internal state (adapted weights, observers, filters); the next step integrates nothing.
///
/// # Safety
/// `controller` is null or a handle from [`nnftsmc_controller_init`]; `err` is null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_reset(
    controller: *mut NnftsmcController,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let s = slot::<ControllerSlot>(controller)?;
            s.controller.reset();
            s.restart();
            Ok(())
        })
    }
}

/// The terms of the last step (zero before the first).
///
/// # Safety
/// `controller` is null or a handle from [`nnftsmc_controller_init`]; `out`, `err` null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_controller_diagnostics(
    controller: *const NnftsmcController,
    out: *mut NnftsmcDiagnostics,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let s = slot::<ControllerSlot>(controller)?;
            let out = output(out, "out")?;
            let d = &s.output.diagnostics;
            *out = NnftsmcDiagnostics {
                position: NnftsmcLoopDiagnostics::from(&d.position),
                attitude: NnftsmcLoopDiagnostics::from(&d.attitude),
                attitude_command: array3(&d.attitude_command),
                virtual_control: array3(&d.virtual_control),
            };
            Ok(())
        })
    }
}

/// Builds the core's rigid-body plant (6-DOF, quaternion attitude, rotor lag and limits, allocation with
/// priorities) with the true parameters `vehicle`, level at rest at the origin, in `buffer`.
///
/// # Safety
/// As [`nnftsmc_controller_init`], for a plant buffer.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_plant_init(
    buffer: *mut c_void,
    size: usize,
    vehicle: *const NnftsmcVehicle,
    out: *mut *mut NnftsmcPlant,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let out = output(out, "out")?;
            let target = place::<PlantSlot>(buffer, size, NNFTSMC_PLANT_ALIGN)?;
            let params = input(vehicle, "vehicle")?.params()?;
            let plant = RigidBodyPlant::new(params).map_err(|e| core_failure("vehicle", e))?;
            target.write(PlantSlot {
                magic: PLANT_MAGIC,
                plant,
            });
            *out = target.cast();
            Ok(())
        })
    }
}

/// Puts the plant at `state` with time 0, rotors at hover speed.
///
/// # Safety
/// `plant` is null or a handle from [`nnftsmc_plant_init`]; `state` null or valid; `err` null or valid.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_plant_reset(
    plant: *mut NnftsmcPlant,
    state: *const NnftsmcState,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let p = slot::<PlantSlot>(plant)?;
            let state = input(state, "state")?.to_core();
            state.validate().map_err(|e| core_failure("state", e))?;
            p.plant.reset(&state);
            Ok(())
        })
    }
}

/// Advances the plant by `dt` (s) with `command` held, no disturbance; `*saturated` (when not null) says
/// whether the rotors could not realise it.
///
/// # Safety
/// `plant` is null or a handle from [`nnftsmc_plant_init`]; `command` null or valid; `saturated`, `err`
/// null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_plant_step(
    plant: *mut NnftsmcPlant,
    command: *const NnftsmcCommand,
    dt: NnftsmcReal,
    saturated: *mut bool,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let p = slot::<PlantSlot>(plant)?;
            let command = input(command, "command")?.to_core();
            if !command.is_finite() {
                return Err(core_failure("", Error::NotFinite { name: "command" }));
            }
            nnftsmc_core::error::positive("dt", dt).map_err(|e| core_failure("", e))?;
            let info = p.plant.step(&command, &Disturbance::none(), dt);
            if let Some(s) = saturated.as_mut() {
                *s = info.saturated;
            }
            Ok(())
        })
    }
}

/// The plant's measured state (Euler angles and their rates).
///
/// # Safety
/// `plant` is null or a handle from [`nnftsmc_plant_init`]; `out`, `err` null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn nnftsmc_plant_state(
    plant: *const NnftsmcPlant,
    out: *mut NnftsmcState,
    err: *mut NnftsmcError,
) -> NnftsmcStatus {
    unsafe {
        boundary(err, || {
            let p = slot::<PlantSlot>(plant)?;
            *output(out, "out")? = NnftsmcState::from(&p.plant.state());
            Ok(())
        })
    }
}

#[cfg(all(not(feature = "std"), feature = "panic-handler", not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Unreachable by design (module docs); a firmware that gets here has its watchdog to reset it.
    loop {
        core::hint::spin_loop();
    }
}
