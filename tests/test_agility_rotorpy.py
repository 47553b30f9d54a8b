"""Agile flight to the vehicle's authority on RotorPy (issue 18, item 3): a few flights of ``benches/agility.py``,
skipped only when RotorPy is not installed. The builders and the flight record are the study's.

- the Hummingbird's 1 m circle at 1.0 g centripetal (a 45° tilt; lost at 1.6 m RMS before the tilt was taken in
  the measured heading) completes, below RotorPy's SE3Control on the same flight;
- RotorPy's PX4 SIH quad on the forward-yaw figure-eight whose heading asks for more angular acceleration than
  its yaw torque gives: the heading lags, the position holds (it completes, the error stays within 0.5 m);
- the Crazyflie's 0.5 m circle at 0.5 g completes.
"""

from __future__ import annotations


import pytest
from bench_loader import load_bench

pytest.importorskip("rotorpy", reason="RotorPy is not installed (pip install 'nnftsmc[rotorpy]')")


agility = load_bench("agility.py")
DURATION = 6.0  # s: 4 s measured after the 2 s transient


def _show(f: dict) -> str:
    rms = "–" if f["rms"] is None else f"{1e3 * f['rms']:.3g} mm"
    return f"{f['controller']} on {f['vehicle']}: completes {f['completes']}, RMS {rms}, error {f['error']}"


def test_the_hummingbird_flies_a_one_g_circle_below_se3control():
    make = lambda: agility.circle(1.0, 1.0)  # noqa: E731
    ours = agility.fly("hummingbird", make, "nn-nftsmc", duration=DURATION)
    peer = agility.fly("hummingbird", make, "se3", duration=DURATION)
    assert ours["completes"], _show(ours)
    assert peer["rms"] is not None, _show(peer)
    assert ours["rms"] < peer["rms"], f"{_show(ours)}; {_show(peer)}"


def test_a_heading_beyond_the_yaw_authority_lags_while_the_position_holds():
    period = agility.FIGURE_EIGHT_PERIODS[-1]
    make = lambda: agility.figure_eight(period)  # noqa: E731
    need = agility.largest_yaw_acceleration(make, period)
    assert need > agility.yaw_authority(agility.VEHICLES["px4-sih"]), "the case must ask beyond the yaw authority"
    f = agility.fly("px4-sih", make, "nn-nftsmc", duration=DURATION)
    assert f["completes"], _show(f)
    assert f["max"] < agility.COMPLETION_BOUND


def test_the_crazyflie_flies_a_half_g_circle():
    f = agility.fly("crazyflie", lambda: agility.circle(0.5, 0.5), "nn-nftsmc", duration=DURATION)
    assert f["completes"], _show(f)


def test_the_builders_are_the_documented_trajectories():
    c = agility.circle(1.0, 1.0).update(0.3)
    assert abs((c["x_ddot"][0] ** 2 + c["x_ddot"][1] ** 2) ** 0.5 - agility.G) < 1e-9
    path = agility.minsnap_path("hummingbird", 1.5)
    start = path.update(0.0)
    assert list(start["x"]) == pytest.approx(list(agility.WAYPOINTS[0]))
    with pytest.raises(ValueError, match="vehicle"):
        agility.minsnap_path("blimp", 1.0)
