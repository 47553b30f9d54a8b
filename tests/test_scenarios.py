"""The paper's scenarios: TOML files, the core's built-ins and SPEC §3's formulas (written here independently)
agree at sample times, joints included; the loader rejects malformed files naming the file and the key."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nnftsmc import _nnftsmc, scenarios

PI = math.pi


# --- SPEC §3, written out independently: (value, first derivative, second derivative) -----------------------


def spec_sim1(t: float):
    table = [(0, (0.6, 0.6, 0.6), 0.5), (10, (0.3, 0.6, 0.6), 0.5), (20, (0.3, 0.3, 0.6), 0.5),
             (30, (0.6, 0.3, 0.6), 0.5), (40, (0.6, 0.6, 0.6), 0.5), (50, (0.6, 0.6, 0.0), 0.0)]
    row = [r for r in table if t >= r[0]] or table[:1]
    p, yaw = row[-1][1], row[-1][2]
    return np.array(p), np.zeros(3), np.zeros(3), yaw


def spec_sim2(t: float, first_altitude: float = 1.0):
    w = PI / 6
    if t < 55:
        x = y = (0.0, 0.0, 0.0)
    else:
        x = (0.3 * math.cos(w * t), -0.3 * w * math.sin(w * t), -0.3 * w * w * math.cos(w * t))
        y = (0.3 * math.sin(w * t), 0.3 * w * math.cos(w * t), -0.3 * w * w * math.sin(w * t))
    z = first_altitude if t < 42 else (0.7 if t < 87 else 0.8)
    p = np.array([x[0], y[0], z])
    v = np.array([x[1], y[1], 0.0])
    a = np.array([x[2], y[2], 0.0])
    return p, v, a, 0.0


def spec_sim3(t: float):
    if t < 4 * PI:
        x = (0.5 * math.cos(t / 2), -0.25 * math.sin(t / 2), -0.125 * math.cos(t / 2))
        y = (0.5 * math.sin(t / 2), 0.25 * math.cos(t / 2), -0.125 * math.sin(t / 2))
        z = (0.125 * t + 1, 0.125, 0.0)
    else:
        if t < 20:
            x, y = (0.5, 0.0, 0.0), (0.25 * t - 3.14, 0.25, 0.0)
        elif t < 30:
            x, y = (0.25 * t - 4.5, 0.25, 0.0), (5 - PI, 0.0, 0.0)
        elif t < 40:
            x, y = (3.0, 0.0, 0.0), (-0.2358 * t + 8.94, -0.2358, 0.0)
        else:
            x, y = (3.0, 0.0, 0.0), (-0.5, 0.0, 0.0)
        if t < 40:
            z = (PI / 2 + 1, 0.0, 0.0)
        else:
            e = math.exp(-0.2 * t + 8.944)
            z = (e, -0.2 * e, 0.04 * e)
    p, v, a = (np.array([x[i], y[i], z[i]]) for i in range(3))
    return p, v, a, 0.0


SPEC = {1: spec_sim1, 2: spec_sim2, 3: spec_sim3}
DURATION = {1: 70.0, 2: 120.0, 3: 80.0}
JOINTS = {1: [10, 20, 30, 40, 50], 2: [42, 55, 87], 3: [4 * PI, 20, 30, 40]}


def sample_times(n: int) -> np.ndarray:
    """Every 10th sample of a 1 kHz run, plus each joint, just before it and one sample after it."""
    t = np.arange(0, round(DURATION[n] * 1000), 10) * 1e-3
    joints = np.array(JOINTS[n], dtype=float)
    return np.sort(np.concatenate([t, joints, joints - 1e-9, joints + 1e-3]))


@pytest.mark.parametrize("n", [1, 2, 3])
def test_toml_reference_matches_spec(n: int) -> None:
    t = sample_times(n)
    ref = scenarios.paper(n).reference(t)
    expected = [SPEC[n](ti) for ti in t]
    np.testing.assert_allclose(ref["position"], np.array([e[0] for e in expected]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref["velocity"], np.array([e[1] for e in expected]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref["acceleration"], np.array([e[2] for e in expected]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref["yaw"], np.array([e[3] for e in expected]), rtol=0, atol=0)
    assert ref["position"].shape == (len(t), 3) and ref["yaw"].shape == (len(t),)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_toml_files_equal_the_core_builtins(n: int) -> None:
    toml, core = scenarios.paper(n), scenarios.builtin(n)
    # Same data (segments, errors, initial state, disturbance, flags), value for value ...
    assert toml.to_dict() == core.to_dict()
    # ... hence the same reference and disturbance wherever they are evaluated.
    t = sample_times(n)
    a, b = toml.reference(t), core.reference(t)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    np.testing.assert_array_equal(toml.disturbance_at(t)["linear"], core.disturbance_at(t)["linear"])


def test_sim3_joints_are_continuous_to_the_seeds_rounding() -> None:
    s = scenarios.paper(3)
    for tj in JOINTS[3]:
        before, after = s.reference([tj - 1e-9])["position"][0], s.reference([tj])["position"][0]
        # the seed's rounded constants (3.14, 8.94, 0.2358, 8.944) leave jumps below 1 cm
        assert np.max(np.abs(after - before)) < 1e-2, (tj, before, after)
    # and the segment after a joint is the one that applies at the joint itself
    assert s.reference([4 * PI])["position"][0, 0] == 0.5
    assert s.reference([40.0])["position"][0, 2] == pytest.approx(math.exp(-8 + 8.944), abs=1e-12)


def test_sim2_first_altitude_is_a_parameter() -> None:
    s = scenarios.paper(2, first_altitude=0.5)
    t = np.array([0.0, 41.999, 42.0, 100.0])
    expected = np.array([spec_sim2(ti, 0.5)[0] for ti in t])
    np.testing.assert_allclose(s.reference(t)["position"], expected, atol=1e-12)
    with pytest.raises(ValueError, match="first_altitude"):
        scenarios.paper(1, first_altitude=0.5)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_disturbances_and_conditions_follow_spec(n: int) -> None:
    s = scenarios.paper(n)
    t = np.linspace(0.0, DURATION[n], 97)
    d = s.disturbance_at(t)
    if n == 1:
        assert d["kind"] == "force" and s.setpoint
        np.testing.assert_allclose(d["linear"], 0.1)
        np.testing.assert_allclose(d["angular"], 0.1)
        assert (s.mass_error, s.inertia_error) == (0.05, (0.05,) * 3)
        assert s.initial.position == (0.0, 0.0, 0.0) and s.initial.attitude == (0.0, 0.0, 0.0)
    else:
        assert d["kind"] == "acceleration" and not s.setpoint
        # the paper's order [φ, θ, ψ, x, y, z]: 0.5 [sin 0.7t, sin 0.5t, cos 0.7t, sin 0.7t, sin 0.4t, sin 0.7t]
        paper_order = np.column_stack([d["angular"], d["linear"]])
        expected = 0.5 * np.column_stack(
            [np.sin(0.7 * t), np.sin(0.5 * t), np.cos(0.7 * t), np.sin(0.7 * t), np.sin(0.4 * t), np.sin(0.7 * t)]
        )
        np.testing.assert_allclose(paper_order, expected, atol=1e-12)
        e = -0.15 if n == 2 else 0.15
        assert (s.mass_error, s.inertia_error) == (e, (e,) * 3)
        # x0 = [φ, θ, ψ, x, y, z] = [0, 0, 0.5, 0.5, 0.5, 0.5]
        assert s.initial.attitude + s.initial.position == (0.0, 0.0, 0.5, 0.5, 0.5, 0.5)
    assert s.duration == DURATION[n]


def test_paper_rejects_other_numbers() -> None:
    for bad in (0, 4, "1", 1.0, True):
        with pytest.raises(ValueError, match="n:"):
            scenarios.paper(bad)  # type: ignore[arg-type]


# --- user files --------------------------------------------------------------------------------------------

GOOD = """
name = "mine"
duration = 12.0
inertia_error = [0.1, 0.0, -0.1]
[initial]
position = [0.0, 0.0, 1.0]
[reference]
z = 1.0
x = { sin = { amplitude = 0.3, frequency = "pi/6", phase = "pi" } }
y = [ { value = 0.0 }, { start = 5.0, poly = [-1.0, 0.2] }, { start = "2*pi + 4", exp = { rate = -0.2, shift = 2.0 } } ]
[disturbance]
kind = "acceleration"
linear = { z = { cos = { amplitude = 0.5, frequency = 0.7 } } }
angular = { yaw = -0.01 }
"""


def test_a_user_file_loads_with_every_form(tmp_path) -> None:
    path = tmp_path / "case.toml"
    path.write_text(GOOD)
    s = scenarios.load(path)
    assert s.name == "mine" and s.steady_state_window == 3.0 and s.inertia_error == (0.1, 0.0, -0.1)
    t = np.array([0.0, 4.0, 6.0, 12.0])
    r = s.reference(t)["position"]
    np.testing.assert_allclose(r[:, 0], 0.3 * np.sin(PI / 6 * t + PI), atol=1e-12)
    np.testing.assert_allclose(r[:, 1], [0.0, 0.0, 0.2 * 6 - 1, math.exp(-0.2 * 12 + 2)], atol=1e-12)
    np.testing.assert_allclose(r[:, 2], 1.0)
    d = s.disturbance_at(t)
    np.testing.assert_allclose(d["linear"][:, 2], 0.5 * np.cos(0.7 * t), atol=1e-12)
    np.testing.assert_allclose(d["angular"], np.column_stack([0 * t, 0 * t, -0.01 + 0 * t]))


@pytest.mark.parametrize(
    "text, key",
    [
        ("duration = 1.0\ndurration = 2.0", "durration"),
        ("mass_error = 0.1", "duration"),
        ("duration = -1.0", "duration"),
        ("duration = 1.0\n[reference]\nx = 'pi +'", "reference.x"),
        ("duration = 1.0\n[reference]\nx = '__import__(\"os\")'", "reference.x"),
        ("duration = 1.0\n[reference]\nq = 1.0", "reference.q"),
        ("duration = 1.0\n[reference]\nx = [ { start = 2.0, value = 1 }, { start = 1.0, value = 0 } ]", "reference.x"),
        ("duration = 1.0\n[reference]\nx = { sin = { amplitude = 1.0 } }", "reference.x.sin"),
        ("duration = 1.0\n[reference]\nx = { sin = { amplitude = 1.0, frequency = 1.0 }, cos = { amplitude = 1.0, frequency = 1.0 } }", "reference.x"),
        ("duration = 1.0\n[reference]\nx = { poly = [1, 2, 3, 4] }", "reference.x.poly"),
        ("duration = 1.0\n[initial]\nposition = [0.0, 1.0]", "initial.position"),
        ("duration = 1.0\nmass_error = -1.5", "mass_error"),
        ("duration = 1.0\nsetpoint = 1", "setpoint"),
        ("duration = 1.0\n[disturbance]\nkind = 'wind'", "disturbance.kind"),
        # a table or number where the kind's name belongs (found by the fuzz test: an AttributeError before)
        ("duration = 1.0\n[disturbance]\nkind = { sin = { amplitude = 1.0 } }", "disturbance.kind"),
        ("duration = 1.0\n[disturbance]\nkind = 3", "disturbance.kind"),
        ("duration = 1.0\n[disturbance]\nangular = { psi = 1.0 }", "disturbance.angular.psi"),
        ("duration = 1.0\n[reference]\nx = " + "[" + ", ".join(f"{{ start = {i}, value = 0 }}" for i in range(17)) + "]", "reference.x"),
        ("duration = [", "toml"),
        # expressions Python evaluates to a complex number, or whose depth its parser cannot take
        ("duration = '(-8)**(1/3)'", "duration"),
        ("duration = 1.0\n[reference]\nx = { sin = { amplitude = '(-1)**0.5', frequency = 1.0 } }", "reference.x.sin.amplitude"),
        ("duration = '" + "+".join(["1"] * 100_000) + "'", "duration"),
        ("duration = '" + "-" * 5_000 + "1'", "duration"),
        ("duration = '" + "(" * 5_000 + "1" + ")" * 5_000 + "'", "duration"),
    ],
)
def test_malformed_files_name_the_file_and_the_key(tmp_path, text: str, key: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        scenarios.load(path)
    message = str(info.value)
    assert str(path) in message and key in message, message
    assert info.value.parameter == key  # type: ignore[attr-defined]
    # a core check's message names its key already: the key once
    assert not message.split(f"{path}: ", 1)[-1].startswith(f"{key}: {key}: "), message
    # a long expression is quoted cut, with its length
    assert len(message) < len(str(path)) + 300, message


def test_a_complex_value_is_named_as_such() -> None:
    with pytest.raises(ValueError, match=r"duration: cannot evaluate '\(-8\)\*\*\(1/3\)': the value is complex"):
        scenarios.loads("duration = '(-8)**(1/3)'")


def test_missing_file_is_file_not_found(tmp_path) -> None:
    with pytest.raises(FileNotFoundError):
        scenarios.load(tmp_path / "nope.toml")


# --- the layout: the core's, the dataclasses its typed views -------------------------------------------------


def _views():
    """`(table path, dataclass view)` of each table of the core's layout, the top level first."""
    s = scenarios.Scenario(name="", duration=1.0)
    tables = {path[:depth] for path, _, _ in _nnftsmc.SCENARIO_LAYOUT for depth in range(len(path))}
    for table in sorted(tables, key=len):
        view = s
        for key in table:
            view = getattr(view, scenarios._FIELD.get(key, key))
        yield table, view


@pytest.mark.parametrize("table, view", list(_views()), ids=lambda v: ".".join(v) if isinstance(v, tuple) else "")
def test_each_dataclass_has_the_fields_of_its_table_in_the_layout(table, view) -> None:
    names = [f.name for f in dataclasses.fields(view)]
    keys = [scenarios._FIELD.get(k, k) for k in scenarios._keys(table)]
    if table == ():
        # the Scenario's own fields besides the layout's: its name and description
        assert sorted(names) == sorted(keys + ["name", "description"])
    else:
        assert names == keys


def test_a_segment_has_the_fields_of_the_cores_segment_layout() -> None:
    assert [f.name for f in dataclasses.fields(scenarios.Segment)] == [k for (k,), _, _ in _nnftsmc.SEGMENT_LAYOUT]


def test_the_dict_layout_round_trips_through_the_core() -> None:
    for n in scenarios.PAPER:
        s = scenarios.paper(n)
        d = s.to_dict()
        assert [p for p, _, _ in _nnftsmc.SCENARIO_LAYOUT] == list(_paths(d))
        assert scenarios.Scenario.from_dict(d, name=s.name, description=s.description) == s
        assert _nnftsmc.check_scenario(d) == d


def _paths(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _paths(v, prefix + (k,))
        else:
            yield prefix + (k,)
