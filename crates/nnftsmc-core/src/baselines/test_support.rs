//! Checks the baselines' unit tests share.

use crate::{Controller, QuadrotorParams, Real, Reference, State, Vec3};

/// At rest on a held reference (position `(1, 2, 3)` m, yaw 0.4 rad, the state on it), each of `steps`
/// updates 1 ms apart commands the hover thrust of `p` to 1e-4 N and torques below `torque_tol` [N m].
pub(crate) fn assert_holds_hover(
    c: &mut dyn Controller,
    p: &QuadrotorParams,
    steps: usize,
    torque_tol: Real,
) {
    let hold = Reference::hold(Vec3::new(1.0, 2.0, 3.0), 0.4);
    let s = State {
        position: hold.position,
        attitude: Vec3::new(0.0, 0.0, 0.4),
        ..State::default()
    };
    for k in 0..steps {
        let out = c.update(k as Real * 1e-3, &s, &hold);
        assert!(
            (out.command.thrust - p.hover_thrust()).abs() < 1e-4,
            "thrust {} at step {k}",
            out.command.thrust
        );
        assert!(
            out.command.torque.amax() < torque_tol,
            "{:?} at step {k}",
            out.command.torque
        );
    }
}
