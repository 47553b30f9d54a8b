//! `simulate`: one closed-loop run in the core on a worker thread (interruptible, see [`watch`]), its samples
//! written into flat buffers reserved up front (within the [`memory`] guard) that become numpy arrays without
//! a copy — or handed to a Python callback chunk by chunk while the run goes on.

use crate::controller;
use crate::convert::{self, dict};
use crate::errors::{invalid, value_error, IntoPyResult};
use crate::memory::{self, max_memory_arg, memory_error, Bytes};
use crate::params::{nominal, PyQuadrotorParams};
use crate::plant::model;
use crate::scenario;
use crate::watch;
use nnftsmc_core::cancel::Cancel;
use nnftsmc_core::metrics::Metrics;
use nnftsmc_core::noise::{Correlated, SensorNoise, DEFAULT_PRESET, PRESETS};
use nnftsmc_core::observer::TanhGains;
use nnftsmc_core::plant::AnyPlant;
use nnftsmc_core::record::{self, EachSeries, Series, RECORD};
use nnftsmc_core::registry::AnyController;
use nnftsmc_core::scenario::Scenario;
use nnftsmc_core::sim::{self, Envelope, Sample, SimConfig, Status, Summary};
use nnftsmc_core::{error, Real, State, Vec3};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::collections::TryReserveError;
use std::sync::mpsc;

/// Bytes one recorded sample takes: [`SAMPLE_VALUES`] reals and the flag `saturated`.
const SAMPLE_BYTES: usize = SAMPLE_VALUES * size_of::<Real>() + size_of::<bool>();

/// Chunks a streamed run holds at once: the one filling, one waiting for Python, the one Python handles.
const CHUNKS_HELD: usize = 3;

/// Values one recorded sample takes in [`Samples`]' buffer: those of every series of [`RECORD`] but its one
/// flag (`saturated`, kept as a bool).
const SAMPLE_VALUES: usize = record::width(&RECORD) - 1;
// the buffer's layout keeps one flag, `saturated`, apart
const _: () = {
    let mut flags = 0;
    let mut i = 0;
    while i < RECORD.len() {
        flags += RECORD[i].is_flag() as usize;
        i += 1;
    }
    assert!(flags == 1 && Series::Saturated.width() == 1);
};

/// The record's layout as the module's `RECORD`: `(name, width, dtype, unit, columns)` for each series of
/// [`RECORD`] in its order — `dtype` the numpy name of its array's (`"bool"` for the flag), `columns` the
/// batch's columns holding its components (empty when a batch does not keep it).
pub(crate) fn record_layout(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    let real = if size_of::<Real>() == 4 {
        "float32"
    } else {
        "float64"
    };
    let rows = RECORD
        .iter()
        .map(|s| {
            let dtype = if s.is_flag() { "bool" } else { real };
            let columns = PyTuple::new(py, s.columns())?;
            Ok((s.name(), s.width(), dtype, s.unit(), columns))
        })
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, rows)
}

/// Where each series of [`RECORD`] starts in [`Samples`]' buffer, in values per sample (its array starts at
/// that times the capacity); the flag's entry is unused.
const STARTS: [usize; RECORD.len()] = {
    let mut starts = [0; RECORD.len()];
    let (mut i, mut at) = (0, 0);
    while i < RECORD.len() {
        starts[i] = at;
        if !RECORD[i].is_flag() {
            at += RECORD[i].width();
        }
        i += 1;
    }
    starts
};

/// The real series of [`RECORD`] with where each starts ([`STARTS`]).
fn arrays() -> impl Iterator<Item = (Series, usize)> {
    RECORD.into_iter().zip(STARTS).filter(|(s, _)| !s.is_flag())
}

/// Recorded samples, each array's values contiguous in one buffer (each real series of [`RECORD`] in turn,
/// [`Series::width`] values a row; see [`arrays`]) with room for `capacity` reserved up front: pushes never
/// reallocate, so a run never aborts on an allocation half-way. The buffer comes from [`POOL`] when a recording of an earlier run has
/// been dropped: its pages are already mapped, where a fresh one page-faults on every 4 KiB it writes (most
/// of what recording cost: 9 000 faults, a third of the run's CPU time, for sim 3 at 1 kHz).
struct Samples {
    capacity: usize,
    len: usize,
    /// `SAMPLE_VALUES × capacity` reserved; written through its spare capacity, its length set by
    /// [`Samples::finish`].
    values: Vec<Real>,
    /// The flag series' values.
    saturated: Vec<bool>,
}

/// Buffers of dropped recordings kept for the next run (at most [`POOL_BYTES`] in all).
static POOL: std::sync::Mutex<Vec<Vec<Real>>> = std::sync::Mutex::new(Vec::new());
/// What [`POOL`] may hold: two recordings of sim 3 at 1 kHz.
const POOL_BYTES: usize = 80 << 20;

/// A buffer of `values` values: the smallest pooled one that fits and is at most twice as large (a short
/// run's arrays would otherwise hold a long run's buffer), else a fresh one.
fn take_buffer(values: usize) -> Result<Vec<Real>, TryReserveError> {
    if let Ok(mut pool) = POOL.lock() {
        let fit = (0..pool.len())
            .filter(|&i| (values..=values.saturating_mul(2)).contains(&pool[i].capacity()))
            .min_by_key(|&i| pool[i].capacity());
        if let Some(i) = fit {
            let mut v = pool.swap_remove(i);
            v.clear();
            return Ok(v);
        }
    }
    let mut v = Vec::new();
    v.try_reserve_exact(values)?;
    Ok(v)
}

/// Keeps `v` for a later run if [`POOL`] has room, else frees it.
fn give_buffer(v: Vec<Real>) {
    let bytes = |v: &Vec<Real>| v.capacity() * size_of::<Real>();
    if let Ok(mut pool) = POOL.lock() {
        if pool.iter().map(bytes).sum::<usize>() + bytes(&v) <= POOL_BYTES {
            pool.push(v);
        }
    }
}

/// The owner of a recording's buffer, the base object of every array `simulate` returns for it: the buffer
/// goes back to [`POOL`] when the last of those arrays is gone.
#[pyclass(frozen, name = "Recording", module = "nnftsmc._nnftsmc")]
struct Recording {
    values: Vec<Real>,
}

impl Drop for Recording {
    fn drop(&mut self) {
        give_buffer(std::mem::take(&mut self.values));
    }
}

impl Samples {
    fn empty() -> Self {
        Self {
            capacity: 0,
            len: 0,
            values: Vec::new(),
            saturated: Vec::new(),
        }
    }

    fn with_capacity(capacity: usize) -> Result<Self, TryReserveError> {
        let values = take_buffer(SAMPLE_VALUES * capacity)?;
        let mut saturated = Vec::new();
        saturated.try_reserve_exact(capacity)?;
        Ok(Self {
            capacity,
            len: 0,
            values,
            saturated,
        })
    }

    fn len(&self) -> usize {
        self.len
    }

    fn is_full(&self) -> bool {
        self.len >= self.capacity
    }

    /// Appends `s` (ignored when full: the reserved room is never exceeded).
    fn push(&mut self, s: &Sample) {
        if self.is_full() {
            return;
        }
        let mut push = Push {
            spare: self.values.spare_capacity_mut(),
            capacity: self.capacity,
            k: self.len,
            sample: s,
        };
        record::each::<{ RECORD.len() }>(&mut push);
        self.saturated.push(s.saturated);
        self.len += 1;
    }

    /// Sets every value not written (past `len` in each array) to zero and the buffer's length: every value
    /// is then initialised.
    fn finish(&mut self) {
        let (cap, len) = (self.capacity, self.len);
        let spare = self.values.spare_capacity_mut();
        for (series, start) in arrays() {
            let w = series.width();
            spare[start * cap + w * len..(start + w) * cap]
                .iter_mut()
                .for_each(|v| _ = v.write(0.0));
        }
        // SAFETY: the pushes wrote [0, len) of each array, the loop the rest: all SAMPLE_VALUES × cap values,
        // which `with_capacity` reserved.
        unsafe { self.values.set_len(SAMPLE_VALUES * cap) };
    }

    /// The samples as `simulate`'s arrays, one for each series of [`RECORD`] in its order: `(n,)` for a
    /// scalar (bool for the flag), `(n, 3)` for a vector, the float ones views into one buffer (no copy) that
    /// a [`Recording`] owns.
    fn into_dict(mut self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        self.finish();
        let (cap, len) = (self.capacity, self.len);
        let owner = Bound::new(
            py,
            Recording {
                values: std::mem::take(&mut self.values),
            },
        )?;
        let values = &owner.get().values;
        // SAFETY (both): `owner`, the arrays' base object, holds the buffer and never reallocates it until
        // it is dropped, after the last array (Python may write through them; nothing in Rust reads it again).
        let column = |at: usize| {
            let view = numpy::ndarray::ArrayView1::from(&values[at..at + len]);
            unsafe { PyArray1::borrow_from_array(&view, owner.clone().into_any()) }.into_any()
        };
        let rows = |at: usize| -> PyResult<Bound<'_, PyAny>> {
            let view = numpy::ndarray::ArrayView2::from_shape((len, 3), &values[at..at + 3 * len])
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
            Ok(
                unsafe { numpy::PyArray2::borrow_from_array(&view, owner.clone().into_any()) }
                    .into_any(),
            )
        };
        let mut arrays = arrays();
        let out = PyDict::new(py);
        for series in RECORD {
            let array = if series.is_flag() {
                PyArray1::from_vec(py, std::mem::take(&mut self.saturated)).into_any()
            } else {
                let (series, start) = arrays.next().expect("every real series has its array");
                match series.width() {
                    1 => column(start * cap),
                    _ => rows(start * cap)?,
                }
            };
            out.set_item(series.name(), array)?;
        }
        Ok(out)
    }
}

/// [`Samples::push`] of `sample` as the `k`-th sample: each real series' values into its array.
struct Push<'a> {
    spare: &'a mut [std::mem::MaybeUninit<Real>],
    capacity: usize,
    k: usize,
    sample: &'a Sample,
}

impl EachSeries for Push<'_> {
    #[inline(always)]
    fn visit<const I: usize>(&mut self) {
        let (series, start) = const { (record::nth(&RECORD, I), STARTS[I % RECORD.len()]) };
        if series.is_flag() {
            return;
        }
        let w = series.width();
        let at = start * self.capacity + w * self.k;
        for (slot, x) in self.spare[at..at + w]
            .iter_mut()
            .zip(series.values(self.sample))
        {
            slot.write(x);
        }
    }
}

impl Drop for Samples {
    fn drop(&mut self) {
        if self.values.capacity() > 0 {
            give_buffer(std::mem::take(&mut self.values));
        }
    }
}

/// Every `every`-th sample of a run into [`Samples`].
struct Recorder {
    every: usize,
    seen: usize,
    samples: Samples,
}

impl Recorder {
    /// Whether `s` was kept.
    fn push(&mut self, s: &Sample) -> bool {
        let keep = self.seen % self.every == 0;
        self.seen += 1;
        if keep {
            self.samples.push(s);
        }
        keep
    }
}

/// Flies `flight` on a worker thread ([`watch::run`]: Ctrl-C stops it) recording into `recorder`. With
/// `on_chunk`, each full chunk (the recorder's capacity) is handed to it as a dict of arrays while the run goes
/// on, then the last, partial one; the samples returned are then none. An allocation of a new chunk that fails
/// stops the run with `MemoryError`.
fn fly(
    py: Python<'_>,
    flight: Flight<'_>,
    mut recorder: Recorder,
    on_chunk: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Summary, Samples)> {
    let cancel = Cancel::new();
    let streaming = on_chunk.is_some();
    let capacity = recorder.samples.capacity;
    let (to_python, chunks) = mpsc::sync_channel::<Samples>(CHUNKS_HELD - 2);
    let cancel_ref = &cancel;
    let (summary, failed, recorder) = watch::run(
        py,
        &cancel,
        move |waker| {
            let mut failed = None;
            let summary = sim::run_cancellable(
                flight.plant,
                flight.controller,
                flight.scenario,
                flight.config,
                cancel_ref,
                |s| {
                    if !recorder.push(s) || !streaming || !recorder.samples.is_full() {
                        return;
                    }
                    match Samples::with_capacity(capacity) {
                        Ok(fresh) => {
                            let full = std::mem::replace(&mut recorder.samples, fresh);
                            // an error means Python stopped listening (it raised): stop too
                            if to_python.send(full).is_err() {
                                cancel_ref.cancel();
                            }
                            waker.wake();
                        }
                        Err(e) => {
                            failed = Some(e);
                            cancel_ref.cancel();
                        }
                    }
                },
            );
            (summary, failed, recorder)
        },
        move |py| {
            if let Some(callback) = on_chunk {
                while let Ok(chunk) = chunks.try_recv() {
                    callback.call1((chunk.into_dict(py)?,))?;
                }
            }
            Ok(())
        },
    )?;
    if let Some(e) = failed {
        return Err(memory_error(
            format_args!("a chunk of {capacity} samples"),
            e,
        ));
    }
    let summary = summary.py()?;
    match on_chunk {
        Some(callback) => {
            if recorder.samples.len() > 0 {
                callback.call1((recorder.samples.into_dict(py)?,))?;
            }
            Ok((summary, Samples::empty()))
        }
        None => Ok((summary, recorder.samples)),
    }
}

/// What [`fly`] flies.
struct Flight<'a> {
    plant: &'a mut AnyPlant,
    controller: &'a mut AnyController,
    scenario: &'a Scenario,
    config: &'a SimConfig,
}

/// The `SimConfig` of `simulate`'s (and `simulate_batch`'s) keyword options.
pub(crate) fn config(
    dt: Real,
    duration: Option<Real>,
    envelope: Option<&Bound<'_, PyAny>>,
    settling_band: Option<Real>,
    setpoint_filter: Option<&Bound<'_, PyAny>>,
    noise: Option<&Bound<'_, PyAny>>,
) -> PyResult<SimConfig> {
    let dt = error::positive("dt", dt).py()?;
    let duration = duration
        .map(|d| error::positive("duration", d))
        .transpose()
        .py()?;
    let defaults = SimConfig::default();
    Ok(SimConfig {
        dt,
        duration,
        envelope: self::envelope(envelope)?,
        setpoint_filter: tanh_gains(setpoint_filter, defaults.setpoint_filter)?,
        settling_band: settling_band.unwrap_or(defaults.settling_band),
        noise: self::noise(noise)?,
    })
}

/// Sensor noise (the state-estimate model of `nnftsmc_core::noise`): `None` for none; a preset name
/// (`"perfect"`, `"mocap"`, `"ekf-mocap"`, `"ekf-gnss"`); or a dict `{preset, position, velocity, attitude,
/// attitude_rate, seed}` whose channels are a number (the white standard deviation per sample, in m, m/s,
/// rad, rad/s) or a dict `{white, markov, correlation_time, bias}`, over the preset's (default none) —
/// every value ≥ 0 and finite, `seed` an integer (default 0). An unknown preset is a `ParameterError`
/// (a `ValueError`) naming `noise.preset` and listing the presets.
pub(crate) fn noise(obj: Option<&Bound<'_, PyAny>>) -> PyResult<SensorNoise> {
    let mut n = SensorNoise::none();
    if let Some(obj) = obj {
        if let Ok(name) = obj.extract::<String>() {
            n = preset(&name)?;
        } else {
            let [p, v, a, r] = State::KEYS;
            let keys = ["preset", p, v, a, r, "seed"];
            let d = dict(obj, "noise", &keys)?;
            if let Some(p) = d.get_item("preset")? {
                let name: String = p.extract().map_err(|_| {
                    invalid(
                        "noise.preset",
                        format_args!("noise.preset: expected a preset name, got {p}"),
                    )
                })?;
                n = preset(&name)?;
            }
            for (key, value) in d.iter() {
                let key: String = key.extract()?;
                match key.as_str() {
                    "preset" => {}
                    "seed" => {
                        n.seed = value.extract::<u64>().map_err(|_| {
                            invalid(
                                "noise.seed",
                                format_args!(
                                    "noise.seed: expected an integer in [0, 2**64), got {value}"
                                ),
                            )
                        })?;
                    }
                    _ => {
                        // `dict` checked the key: one of the channels
                        let slots = State::KEYS.iter().zip(n.channels_mut());
                        if let Some((_, (white, correlated))) =
                            slots.into_iter().find(|(k, _)| **k == key)
                        {
                            channel(&value, &key, white, correlated)?;
                        }
                    }
                }
            }
        }
    }
    n.validate().map_err(|e| value_error(e, None))?;
    Ok(n)
}

/// The preset `name`, or a `ParameterError` naming `noise.preset` and listing the presets.
pub(crate) fn preset(name: &str) -> PyResult<SensorNoise> {
    SensorNoise::preset(name).map_err(|_| {
        invalid(
            "noise.preset",
            format_args!(
                "noise.preset: unknown preset {name:?} (valid: {})",
                PRESETS.join(", ")
            ),
        )
    })
}

/// One channel of [`noise`]: a number (the white part; the correlated part kept) or
/// `{white, markov, correlation_time, bias}` (missing keys keep the preset's).
fn channel(
    value: &Bound<'_, PyAny>,
    key: &str,
    white: &mut Real,
    correlated: &mut Correlated,
) -> PyResult<()> {
    let what = format!("noise.{key}");
    if value.cast::<PyDict>().is_err() {
        *white = convert::real(value, &what)?;
        return Ok(());
    }
    let d = dict(value, &what, &Correlated::CHANNEL_KEYS)?;
    let slots = correlated.channel_mut(white);
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        let x = convert::real(&v, &format!("{what}.{k}"))?;
        // `dict` checked the key: one of the channel's
        if let Some(i) = Correlated::CHANNEL_KEYS.iter().position(|c| *c == k) {
            *slots[i] = x;
        }
    }
    Ok(())
}

/// The noise as the dict [`noise`] reads (without `seed`): a channel is its white standard deviation, or
/// `{white, markov, correlation_time, bias}` where a correlated part is on.
pub(crate) fn noise_dict<'py>(py: Python<'py>, n: &SensorNoise) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for ((name, w), c) in State::KEYS
        .iter()
        .zip(n.white())
        .zip(n.correlated.channels())
    {
        if c.is_zero() {
            d.set_item(*name, w)?;
        } else {
            let cd = PyDict::new(py);
            for (key, x) in Correlated::CHANNEL_KEYS.iter().zip(c.channel(w)) {
                cd.set_item(*key, x)?;
            }
            d.set_item(*name, cd)?;
        }
    }
    Ok(d)
}

/// The names of the state-estimate presets (`nnftsmc_core::noise::PRESETS`) and the flight rule's default.
#[pyfunction]
pub(crate) fn noise_presets() -> (Vec<&'static str>, &'static str) {
    (PRESETS.to_vec(), DEFAULT_PRESET)
}

/// The standard deviations of a noise model as the core's preset or dict gives them (for inspection):
/// [`noise_dict`] of [`noise`].
#[pyfunction]
#[pyo3(signature = (noise))]
pub(crate) fn noise_model<'py>(
    py: Python<'py>,
    noise: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    noise_dict(py, &self::noise(noise)?)
}

fn envelope(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Envelope> {
    let mut e = Envelope::default();
    if let Some(obj) = obj {
        let d = dict(
            obj,
            "envelope",
            &[
                "max_tilt",
                "max_speed",
                "max_tracking_error",
                "max_saturation_time",
            ],
        )?;
        for (key, value) in d.iter() {
            let key: String = key.extract()?;
            let v = convert::real(&value, &format!("envelope.{key}"))?;
            match key.as_str() {
                "max_tilt" => e.max_tilt = v,
                "max_speed" => e.max_speed = v,
                "max_tracking_error" => e.max_tracking_error = v,
                _ => e.max_saturation_time = v,
            }
        }
    }
    Ok(e)
}

fn tanh_gains(obj: Option<&Bound<'_, PyAny>>, default: TanhGains) -> PyResult<TanhGains> {
    let mut g = default;
    if let Some(obj) = obj {
        let d = dict(obj, "setpoint_filter", &["r", "a1", "a2", "b1", "b2"])?;
        for (key, value) in d.iter() {
            let key: String = key.extract()?;
            let v = convert::real(&value, &format!("setpoint_filter.{key}"))?;
            match key.as_str() {
                "r" => g.r = v,
                "a1" => g.a1 = v,
                "a2" => g.a2 = v,
                "b1" => g.b1 = v,
                _ => g.b2 = v,
            }
        }
    }
    g.validate()
        .map_err(|e| value_error(e, Some(&format!("setpoint_filter.{}", e.parameter()))))?;
    Ok(g)
}

fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = |v: &Vec3| PyArray1::from_slice(py, v.as_slice());
    let c = |c: &[Real; 4]| PyArray1::from_slice(py, c);
    d.set_item("duration", m.duration)?;
    d.set_item("rmse", v(&m.rmse))?;
    d.set_item("rmse_norm", m.rmse_norm)?;
    d.set_item("iae", v(&m.iae))?;
    d.set_item("ise", v(&m.ise))?;
    d.set_item("itae", v(&m.itae))?;
    d.set_item("max_error", v(&m.max_error))?;
    d.set_item("steady_state_rms", v(&m.steady_state_rms))?;
    d.set_item("steady_state_rms_norm", m.steady_state_rms_norm)?;
    d.set_item("steady_state_start", m.steady_state_start)?;
    d.set_item("attitude_rmse", v(&m.attitude_rmse))?;
    d.set_item("settling_time", m.settling_time)?;
    d.set_item("settling_band", m.settling_band)?;
    d.set_item("effort", c(&m.effort))?;
    d.set_item("chattering", c(&m.chattering))?;
    d.set_item("peak_input", c(&m.peak_input))?;
    d.set_item("saturation_fraction", m.saturation_fraction)?;
    Ok(d)
}

fn status_dict<'py>(py: Python<'py>, s: &Status, steps: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match s {
        Status::Completed => {
            d.set_item("status", "completed")?;
            d.set_item("t", py.None())?;
            d.set_item("reason", py.None())?;
        }
        Status::Diverged { t, reason } => {
            d.set_item("status", "diverged")?;
            d.set_item("t", *t)?;
            d.set_item("reason", reason.name())?;
        }
        Status::Cancelled { t } => {
            d.set_item("status", "cancelled")?;
            d.set_item("t", *t)?;
            d.set_item("reason", py.None())?;
        }
    }
    d.set_item("steps", steps)?;
    Ok(d)
}

/// `sample_every` from any object: a huge int, a float or a non-positive value is a named `ValueError`, never
/// an `OverflowError`.
pub(crate) fn positive_count(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    positive_integer(obj, "sample_every")
}

/// `chunk_size`, as [`positive_count`].
fn chunk_size_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    positive_integer(obj, "chunk_size")
}

pub(crate) fn positive_integer(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    obj.extract::<i64>()
        .ok()
        .and_then(|e| usize::try_from(e).ok())
        .filter(|&e| e >= 1)
        .ok_or_else(|| invalid(name, format_args!("{name} must be a positive integer")))
}

/// The memory guard of [`simulate`]: `rows` samples kept (of `steps`, every `every`-th), all at once or
/// `chunk`-wise when streaming.
fn check_memory(
    limit: &memory::Limit,
    steps: usize,
    every: usize,
    rows: usize,
    chunk: Option<usize>,
) -> PyResult<()> {
    if let Some(chunk) = chunk {
        let held = chunk.min(rows);
        return limit.check(
            (CHUNKS_HELD * SAMPLE_BYTES) as u128 * held as u128,
            "chunk_size",
            format_args!("streaming chunks of {held} samples of {SAMPLE_BYTES} bytes ({CHUNKS_HELD} held at once)"),
            "ask for smaller chunks",
        );
    }
    let fitting = usize::try_from(limit.bytes / SAMPLE_BYTES as u64).unwrap_or(usize::MAX);
    let advice = if fitting == 0 {
        "stream the samples to a callback (on_chunk=...)".to_string()
    } else {
        format!(
            "record fewer samples (sample_every={} fits), fly a shorter duration, or stream them to a \
             callback (on_chunk=...)",
            steps.div_ceil(fitting)
        )
    };
    limit.check(
        SAMPLE_BYTES as u128 * rows as u128,
        "duration",
        format_args!(
            "recording {rows} samples of {SAMPLE_BYTES} bytes ({} of {steps})",
            memory::cadence(every)
        ),
        advice,
    )
}

/// Runs `scenario` (the dict layout of `check_scenario`) with the named controller and plant at period `dt`
/// [s]. `params` are the nominal parameters (Set A when `None`): the controller knows them, the plant flies
/// them with the scenario's mass and inertia errors. `gains` (`{key: number | [3 numbers]}`) change the
/// controller's starting gains, chosen by `gain_set` (the core's `GainSet`: `"auto"` — its flight gains for
/// the nominal vehicle at `rate` [Hz, default `1/dt`] on the rigid-body plant for the controllers the flight
/// rule covers, its defaults otherwise —, `"default"` the paper's, `"flight"` the flight rule's); `duration` overrides the scenario's; `envelope` (`max_tilt`, `max_speed`,
/// `max_tracking_error`, `max_saturation_time`) and `setpoint_filter` (`r`, `a1`, `a2`, `b1`, `b2`) change
/// the defaults of `nnftsmc_core::sim::SimConfig`; `settling_band` [m]. Every `sample_every`-th step is
/// recorded (metrics always use every step).
///
/// The run happens on a worker thread; Ctrl-C stops it within [`watch::POLL`] (`KeyboardInterrupt`). Before
/// it allocates, the samples it will record are checked against the memory limit (`max_memory` [bytes], see
/// [`memory`]): a `ParameterError` naming `duration` when they do not fit, a `MemoryError` if the
/// reservation still fails. With `on_chunk`, the samples are instead handed to `on_chunk(dict)` in chunks of
/// `chunk_size` (the dict holds the arrays below for those samples) while the run goes on, and the returned
/// arrays are empty: memory holds at most three chunks (`chunk_size` is then what the guard checks). 65 536
/// samples a chunk by default: 31 MB in `f64`, 55 chunks for an hour at 1 kHz.
///
/// Returns a dict: an array for each series of the core's `record::RECORD` (the module's `RECORD`), in its
/// order — `t` `(n,)`, `position`, … `(n, 3)`, `thrust` `(n,)`, …, `saturated` `(n,)` bool, …,
/// `attitude.eta_hat`; `status` (`status`, `t`, `reason`, `steps`), `metrics`, `gains` (every gain that
/// flew) and `gain_set` (`"flight"` or `"default"`: where they started).
#[pyfunction]
#[pyo3(signature = (scenario, controller = "nn-nftsmc", plant = "paper", dt = 1e-3, *, params = None,
    gains = None, duration = None, envelope = None, settling_band = None, setpoint_filter = None,
    noise = None, sample_every = 1, max_memory = None, on_chunk = None, chunk_size = 65536,
    gain_set = "auto", rate = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    controller: &str,
    plant: &str,
    dt: Real,
    params: Option<PyRef<'py, PyQuadrotorParams>>,
    gains: Option<&Bound<'py, PyDict>>,
    duration: Option<Real>,
    envelope: Option<&Bound<'py, PyAny>>,
    settling_band: Option<Real>,
    setpoint_filter: Option<&Bound<'py, PyAny>>,
    noise: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = positive_count)] sample_every: usize,
    #[pyo3(from_py_with = max_memory_arg)] max_memory: Option<u64>,
    on_chunk: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = chunk_size_arg)] chunk_size: usize,
    gain_set: &str,
    rate: Option<Real>,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario::from_py(scenario)?;
    let kind = controller::kind(controller)?;
    let model = model(plant)?;
    let config = self::config(
        dt,
        duration,
        envelope,
        settling_band,
        setpoint_filter,
        noise,
    )?;
    let every = sample_every;
    let (dt, duration) = (config.dt, config.duration);
    let nominal = nominal(params);
    let set = controller::gain_set(gain_set)?;
    let rate = match rate {
        Some(r) => error::positive("rate", r).py()?,
        None => 1.0 / dt,
    };
    let (gains, gain_set) =
        controller::run_gains(set, kind, gains, model, &nominal, rate, &config.noise)?;
    let mut controller = AnyController::new(&nominal, &gains).py()?;
    let mut plant = scenario.plant(model, &nominal).py()?;
    let steps = sim::steps(duration.unwrap_or(scenario.duration), dt).py()?;
    convert::callable(on_chunk, "on_chunk")?;
    let rows = steps.div_ceil(every);
    let chunk = on_chunk.map(|_| chunk_size);
    check_memory(&memory::limit(max_memory)?, steps, every, rows, chunk)?;
    let capacity = chunk.unwrap_or(rows).min(rows);
    let samples = Samples::with_capacity(capacity).map_err(|e| {
        memory_error(
            format_args!(
                "{capacity} samples ({})",
                Bytes(capacity as u128 * SAMPLE_BYTES as u128)
            ),
            e,
        )
    })?;
    let recorder = Recorder {
        every,
        seen: 0,
        samples,
    };
    let flight = Flight {
        plant: &mut plant,
        controller: &mut controller,
        scenario: &scenario,
        config: &config,
    };
    let (summary, samples) = fly(py, flight, recorder, on_chunk)?;

    let out = samples.into_dict(py)?;
    out.set_item("status", status_dict(py, &summary.status, summary.steps)?)?;
    out.set_item("metrics", metrics_dict(py, &summary.metrics)?)?;
    out.set_item("gains", controller::gains_dict(py, &gains)?)?;
    out.set_item("gain_set", gain_set)?;
    Ok(out)
}
