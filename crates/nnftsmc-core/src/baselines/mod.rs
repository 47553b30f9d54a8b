//! Baseline controllers the paper's claim is measured against (SPEC §4), all through
//! [`crate::controller::Controller`]:
//!
//! - [`Pid`] (`"pid"`) — cascaded PID as PX4 and the Crazyflie fly it;
//! - [`Se3`] (`"se3"`) — geometric tracking control on SE(3) (Lee, Leok, McClamroch 2010).
//!
//! Each has a gains struct with a documented, fairly tuned `Default`, a `validate()`, and [`crate::Tunable`]
//! keys. Controllers know only the nominal parameters.

mod geometry;
pub mod pid;
pub mod se3;

pub use pid::{Pid, PidGains, PidLoopGains};
pub use se3::{Se3, Se3Gains};
