//! Baseline controllers the paper's claim is measured against (SPEC §4), all through
//! [`crate::controller::Controller`]:
//!
//! - [`Gftsmc`] (`"gftsmc"`) — global fast terminal sliding mode control (Xiong, Zhang 2017) in the
//!   [`crate::cascade::Cascade`], the seed's baseline in sim 1;
//! - [`Pid`] (`"pid"`) — cascaded PID as PX4 and the Crazyflie fly it;
//! - [`Se3`] (`"se3"`) — geometric tracking control on SE(3) (Lee, Leok, McClamroch 2010);
//! - [`Px4`] (`"px4"`) — PX4's multicopter cascade (`mc_pos_control`, `mc_att_control`, `mc_rate_control`)
//!   with its anti-windup, roll/pitch ahead of yaw and its flight rule ([`Px4Gains::for_vehicle`]);
//! - [`Indi`] (`"indi"`) — differential-flatness feedforward with incremental nonlinear dynamic inversion of
//!   the angular and linear accelerations (Tal & Karaman, IEEE TCST 2021) and its flight rule
//!   ([`IndiGains::for_vehicle`]);
//! - [`Sosmc`] (`"sosmc"`) — second-order (super-twisting) sliding mode control (Zheng, Xiong, Luo 2014),
//!   the seed's baseline in sims 2 and 3.
//!
//! Tuning rule shared by the seed's baselines (each `Default` records its numbers; PX4 and INDI have flight
//! rules from the vehicle and the rate instead, whose outer bandwidths were set on this rule's grid): on the
//! seed's Euler-angle plant with
//! Set A nominal parameters and the seed's three scenarios, the rotation is held at ≈ 17–20 rad/s (2.5×
//! below a 20 ms motor) and the translational (outer or surface) bandwidth raised on a ×1.25 grid until the
//! mean torque chattering over the three scenarios doubles or a scenario's steady-state error grows; the
//! default is one grid step below the last improving point. Robust (switching) gains are sized to the
//! scenarios' uncertainty bounds.
//!
//! Each has a gains struct with a documented, fairly tuned `Default`, a `validate()`, and [`crate::Tunable`]
//! keys. Controllers know only the nominal parameters.

mod geometry;
pub mod gftsmc;
pub mod indi;
pub mod lowpass;
pub mod pid;
pub mod px4;
pub mod se3;
pub mod sosmc;
#[cfg(test)]
mod test_support;

pub use gftsmc::{Gftsmc, GftsmcGains, GftsmcLaw, GftsmcLoopGains, GuardCounts};
pub use indi::{Indi, IndiGains};
pub use pid::{Pid, PidGains, PidLoopGains};
pub use px4::{Px4, Px4Gains};
pub use se3::{Se3, Se3Gains};
pub use sosmc::{Sosmc, SosmcGains, SuperTwistingGains};
