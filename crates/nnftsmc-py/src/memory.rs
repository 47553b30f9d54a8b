//! The memory guard: before a run allocates what it will record, the bytes it will hold are compared with a
//! limit, so that a typo (`duration=1e7`: 10¹⁰ samples) is a `ParameterError` naming the parameter, not an
//! abort that takes the interpreter with it. Allocations that still fail (other processes, fragmentation)
//! are reserved with `try_reserve` and become `MemoryError`.
//!
//! **The limit** is, in this order: the call's `max_memory=` (bytes); the environment variable
//! `NNFTSMC_MAX_MEMORY` (bytes), read at every call; else half of what this process may use — the smallest
//! of the machine's physical memory, the container's memory limit (cgroup v2 `memory.max` or v1
//! `memory.limit_in_bytes`) and the address-space limit (`ulimit -v`) — or 4 GiB where none of them can be
//! read. Half, because the recorded arrays are rarely the last copy: a `to_pandas()`, an FFT or a plot
//! of them needs room too.

use crate::errors::invalid;
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use std::collections::TryReserveError;
use std::fmt;

/// The environment variable that sets the default limit [bytes].
pub(crate) const ENV: &str = "NNFTSMC_MAX_MEMORY";

/// The default limit where the machine's memory cannot be read [bytes].
const FALLBACK: u64 = 4 << 30;

/// `max_memory` from any object: a non-negative integer number of bytes, else a `ParameterError`.
pub(crate) fn max_memory_arg(obj: &Bound<'_, PyAny>) -> PyResult<Option<u64>> {
    if obj.is_none() {
        return Ok(None);
    }
    obj.extract::<u64>().map(Some).map_err(|_| {
        invalid(
            "max_memory",
            format_args!("max_memory: expected a number of bytes (an integer >= 0), got {obj}"),
        )
    })
}

/// The limit in force for a call given `max_memory` (see the module docs), and where it comes from.
pub(crate) fn limit(max_memory: Option<u64>) -> PyResult<Limit> {
    if let Some(bytes) = max_memory {
        return Ok(Limit {
            bytes,
            source: "set by max_memory=",
        });
    }
    if let Some(text) = std::env::var_os(ENV) {
        let text = text.to_string_lossy();
        let bytes = text.trim().replace('_', "").parse::<u64>().map_err(|_| {
            invalid(
                "max_memory",
                format_args!("{ENV}: expected a number of bytes (an integer >= 0), got {text:?}"),
            )
        })?;
        return Ok(Limit {
            bytes,
            source: "set by NNFTSMC_MAX_MEMORY",
        });
    }
    Ok(Limit {
        bytes: available().map_or(FALLBACK, |b| b / 2),
        source:
            "half the memory this process may use; max_memory= or NNFTSMC_MAX_MEMORY changes it",
    })
}

/// A memory limit and where it comes from (for the message).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limit {
    pub(crate) bytes: u64,
    source: &'static str,
}

impl Limit {
    /// `Ok` when `needed` bytes fit, else a `ParameterError` naming `parameter`: "`parameter`: `what` would
    /// take N, above the memory limit of M (where M comes from); `advice`".
    pub(crate) fn check(
        &self,
        needed: u128,
        parameter: &str,
        what: impl fmt::Display,
        advice: impl fmt::Display,
    ) -> PyResult<()> {
        if needed <= u128::from(self.bytes) {
            return Ok(());
        }
        Err(invalid(
            parameter,
            format_args!(
                "{parameter}: {what} would take {}, above the memory limit of {} ({}); {advice}",
                Bytes(needed),
                Bytes(self.bytes.into()),
                self.source,
            ),
        ))
    }
}

/// A byte count for people, to three significant digits: `4.73 GB`, `12.6 GB`, `473 bytes`.
pub(crate) struct Bytes(pub(crate) u128);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 6] = ["kB", "MB", "GB", "TB", "PB", "EB"];
        if self.0 < 1000 {
            return write!(f, "{} bytes", self.0);
        }
        let mut value = self.0 as f64;
        let mut unit = "bytes";
        for u in UNITS {
            if value < 1000.0 {
                break;
            }
            value /= 1000.0;
            unit = u;
        }
        let decimals = if value < 10.0 {
            2
        } else if value < 100.0 {
            1
        } else {
            0
        };
        write!(f, "{value:.decimals$} {unit}")
    }
}

/// How often samples are kept, for a message: `every step`, `one every 10 steps`.
pub(crate) fn cadence(every: usize) -> String {
    if every == 1 {
        "every step".to_string()
    } else {
        format!("one every {every} steps")
    }
}

/// `MemoryError` for an allocation of `what` that failed.
pub(crate) fn memory_error(what: impl fmt::Display, error: TryReserveError) -> PyErr {
    PyMemoryError::new_err(format!("cannot allocate {what}: {error}"))
}

/// What this process may use [bytes]: the smallest of the known bounds, `None` when none is known.
fn available() -> Option<u64> {
    [physical(), container(), address_space()]
        .into_iter()
        .flatten()
        .min()
}

#[cfg(unix)]
fn physical() -> Option<u64> {
    // SAFETY: sysconf reads a system constant; it has no preconditions and touches no memory of ours.
    let (pages, size) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    let (pages, size) = (u64::try_from(pages).ok()?, u64::try_from(size).ok()?);
    pages.checked_mul(size).filter(|&b| b > 0)
}

#[cfg(not(unix))]
fn physical() -> Option<u64> {
    None
}

#[cfg(unix)]
fn address_space() -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one `rlimit` into the struct we own and pass by a valid pointer.
    let ok = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0;
    // `rlim_t` is `u64` on Linux and macOS but not on every unix
    #[allow(clippy::unnecessary_cast)]
    (ok && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur as u64)
}

#[cfg(not(unix))]
fn address_space() -> Option<u64> {
    None
}

/// The memory limit of this process's cgroup (Linux containers), v2 then v1; "max" or an absurd v1 value
/// (no limit) is `None`.
fn container() -> Option<u64> {
    [
        "/sys/fs/cgroup/memory.max",
        "/sys/fs/cgroup/memory/memory.limit_in_bytes",
    ]
    .iter()
    .filter_map(|path| std::fs::read_to_string(path).ok())
    .filter_map(|text| text.trim().parse::<u64>().ok())
    .find(|&b| b > 0 && b < (1 << 60))
}

/// The memory limit a call of `simulate` or `simulate_batch` gets with `max_memory` (see the module docs)
/// [bytes].
#[pyfunction]
#[pyo3(signature = (max_memory = None))]
pub(crate) fn memory_limit(
    #[pyo3(from_py_with = max_memory_arg)] max_memory: Option<u64>,
) -> PyResult<u64> {
    Ok(limit(max_memory)?.bytes)
}
