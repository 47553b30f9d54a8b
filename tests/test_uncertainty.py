"""The scenario's ``uncertainty`` table: each kind changes a short flight on both plants, none leaves it bit for
bit as before (the golden record, ``test_golden.py``, checks that against runs made before the table existed),
TOML files and dicts carry it (round trip included), and bad values raise errors naming the key."""

from __future__ import annotations

import numpy as np
import pytest

import nnftsmc
from nnftsmc import _nnftsmc
from nnftsmc.scenarios import DisturbanceProfile, GroundEffect, Payload, RotorLoss, Uncertainty, loads

PLANTS = ("paper", "rigid-body")

KINDS = {
    "quadratic_drag": Uncertainty(quadratic_drag=(0.05, 0.05, 0.1)),
    "parasitic_drag": Uncertainty(parasitic_drag=(0.05, 0.02, 0.1)),
    "ground_effect": Uncertainty(ground_effect=GroundEffect(gain=0.3, height=0.2)),
    "rotor_loss": Uncertainty(rotor_loss=RotorLoss(time=1.0, rotor=2, fraction=0.2)),
    "payload": Uncertainty(payload=Payload(time=1.0, mass_fraction=0.2)),
}


def fly(scenario: nnftsmc.scenarios.Scenario, plant: str) -> nnftsmc.SimulationResult:
    return nnftsmc.simulate(scenario, "pid", plant, duration=3)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_each_kind_changes_a_short_flight(kind: str, plant: str) -> None:
    # sim 1's take-off from the ground (the ground effect acts there) and moves (drag acts); without its
    # 0.1 N m torques, more than the rigid body's rotors give the PID room for
    base = nnftsmc.scenarios.paper(1).replace(disturbance=DisturbanceProfile())
    plain = fly(base, plant)
    uncertain = fly(base.replace(uncertainty=KINDS[kind]), plant)
    assert plain.completed and uncertain.completed
    assert not np.array_equal(plain.position, uncertain.position)
    if kind in ("rotor_loss", "payload"):
        # nothing changes before the effect's time (1 s), the first sample after it differs
        before = plain.t < 1.0
        np.testing.assert_array_equal(plain.position[before], uncertain.position[before])
        np.testing.assert_array_equal(plain.thrust[before], uncertain.thrust[before])


@pytest.mark.parametrize("plant", PLANTS)
def test_no_uncertainty_is_bit_identical_to_a_scenario_without_the_table(plant: str) -> None:
    sc = nnftsmc.scenarios.paper(3)
    d = sc.to_dict()
    del d["uncertainty"]
    assert _nnftsmc.check_scenario(d)["uncertainty"] == Uncertainty().to_dict()
    with_none = nnftsmc.simulate(sc.replace(uncertainty=Uncertainty()), "nn-nftsmc", plant, duration=2)
    before = nnftsmc.simulate(3, "nn-nftsmc", plant, duration=2)
    for name in ("position", "velocity", "attitude", "thrust", "torque"):
        np.testing.assert_array_equal(getattr(with_none, name), getattr(before, name))
    assert with_none.metrics.keys() == before.metrics.keys()
    for key, value in before.metrics.items():
        np.testing.assert_array_equal(with_none.metrics[key], value, err_msg=key)


TOML = """
duration = 5.0
[reference]
z = 1.0
[uncertainty]
quadratic_drag = 0.02
parasitic_drag = [0.01, 0.01, "3*0.01"]
ground_effect = { gain = 0.2 }
rotor_loss = { time = 2.0, rotor = 3, fraction = 0.5 }
payload = { time = 1.5, mass_fraction = 0.25 }
"""


def test_a_toml_table_parses_and_round_trips() -> None:
    sc = loads(TOML)
    u = sc.uncertainty
    assert u.quadratic_drag == (0.02, 0.02, 0.02)
    assert u.parasitic_drag == pytest.approx((0.01, 0.01, 0.03))
    assert u.ground_effect == GroundEffect(gain=0.2, height=0.1)  # the default height
    assert u.rotor_loss == RotorLoss(time=2.0, rotor=3, fraction=0.5)
    assert u.payload == Payload(time=1.5, mass_fraction=0.25)
    again = nnftsmc.scenarios.Scenario.from_dict(sc.to_dict(), name=sc.name)
    assert again == sc
    assert _nnftsmc.check_scenario(sc.to_dict())["uncertainty"] == u.to_dict()
    # the paper's files have none
    assert nnftsmc.scenarios.paper(2).uncertainty == Uncertainty()
    assert nnftsmc.scenarios.builtin(2).uncertainty == Uncertainty()


@pytest.mark.parametrize(
    "table, key",
    [
        ("rotor_loss = { rotor = 4, fraction = 0.1 }", "uncertainty.rotor_loss.rotor"),
        ("rotor_loss = { rotor = 1.5 }", "uncertainty.rotor_loss.rotor"),
        ("rotor_loss = { rotor = true }", "uncertainty.rotor_loss.rotor"),
        ("rotor_loss = { fraction = 1.5 }", "uncertainty.rotor_loss.fraction"),
        ("rotor_loss = { fraction = -0.1 }", "uncertainty.rotor_loss.fraction"),
        ("rotor_loss = { time = -1.0, fraction = 0.1 }", "uncertainty.rotor_loss.time"),
        ("rotor_loss = { when = 1.0 }", "uncertainty.rotor_loss.when"),
        ("ground_effect = { gain = 0.1, height = -1.0 }", "uncertainty.ground_effect.height"),
        ("ground_effect = { gain = -0.1 }", "uncertainty.ground_effect.gain"),
        ("ground_effect = 0.2", "uncertainty.ground_effect"),
        ("payload = { mass_fraction = -1.0 }", "uncertainty.payload.mass_fraction"),
        ('payload = { mass_fraction = "nan" }', "uncertainty.payload.mass_fraction"),
        ("quadratic_drag = [0.1, 0.2]", "uncertainty.quadratic_drag"),
        ("quadratic_drag = -0.1", "uncertainty.quadratic_drag"),
        ("parasitic_drag = [0.1, -0.2, 0.1]", "uncertainty.parasitic_drag"),
        ("wind = 1.0", "uncertainty.wind"),
    ],
)
def test_bad_toml_values_name_the_key(table: str, key: str) -> None:
    with pytest.raises(ValueError) as e:
        loads(f"duration = 1.0\n[uncertainty]\n{table}\n")
    assert e.value.parameter == key  # type: ignore[attr-defined]
    assert key in str(e.value)


@pytest.mark.parametrize(
    "uncertainty, key",
    [
        ({"rotor_loss": {"rotor": 4, "fraction": 0.1}}, "uncertainty.rotor_loss.rotor"),
        ({"rotor_loss": {"rotor": -1}}, "uncertainty.rotor_loss.rotor"),
        ({"rotor_loss": {"fraction": 2.0}}, "uncertainty.rotor_loss.fraction"),
        ({"ground_effect": {"height": 0.0}}, "uncertainty.ground_effect.height"),
        ({"payload": {"time": "soon"}}, "uncertainty.payload.time"),
        ({"quadratic_drag": [1.0, float("nan"), 1.0]}, "uncertainty.quadratic_drag"),
        ({"drag": 1.0}, "uncertainty.drag"),
        ([1.0], "uncertainty"),
    ],
)
def test_bad_dict_values_name_the_key(uncertainty: object, key: str) -> None:
    d = nnftsmc.scenarios.paper(1).to_dict()
    d["uncertainty"] = uncertainty
    with pytest.raises(nnftsmc.ParameterError) as e:
        _nnftsmc.check_scenario(d)
    assert e.value.parameter == key  # type: ignore[attr-defined]


def test_the_dict_layout_broadcasts_a_scalar_drag() -> None:
    d = nnftsmc.scenarios.paper(1).to_dict()
    d["uncertainty"] = {"quadratic_drag": 0.1, "rotor_loss": {"rotor": 1}}
    u = _nnftsmc.check_scenario(d)["uncertainty"]
    assert u["quadratic_drag"] == [0.1, 0.1, 0.1]
    assert u["rotor_loss"] == {"time": 0.0, "rotor": 1, "fraction": 0.0}


def test_the_schemas_example_table_parses() -> None:
    # the module docs' TOML example, from its [uncertainty] line to the end of the block
    doc = nnftsmc.scenarios.__doc__ or ""
    block = doc.split(".. code-block:: toml", 1)[1].split("\nA segment holds", 1)[0]
    table = block[block.index("[uncertainty]") :]
    u = loads("duration = 10.0\n" + "\n".join(line.strip() for line in table.splitlines())).uncertainty
    assert u.rotor_loss == RotorLoss(time=5.0, rotor=0, fraction=0.3)
    assert u.payload == Payload(time=8.0, mass_fraction=0.2)
    assert u.ground_effect == GroundEffect(gain=0.2, height=0.1)


def test_every_field_of_the_dataclasses_is_a_key_of_the_toml_table_and_of_the_bindings_layout() -> None:
    # The dataclasses' fields are the Python side's schema (to_dict, from_dict and the TOML reader take their
    # keys from them); the binding's codec must read and write the same keys, in the same order.
    u = Uncertainty(
        quadratic_drag=(0.1, 0.2, 0.3),
        parasitic_drag=(0.01, 0.02, 0.03),
        ground_effect=GroundEffect(gain=0.2, height=0.3),
        rotor_loss=RotorLoss(time=1.0, rotor=2, fraction=0.25),
        payload=Payload(time=1.5, mass_fraction=0.1),
    )
    d = u.to_dict()
    lines = ["duration = 5.0", "[uncertainty]"]
    lines += [f"{k} = {v}" for k, v in d.items() if not isinstance(v, dict)]
    for table, values in d.items():
        if isinstance(values, dict):
            lines += [f"[uncertainty.{table}]"] + [f"{k} = {v}" for k, v in values.items()]
    sc = loads("\n".join(lines))
    assert sc.uncertainty == u
    back = _nnftsmc.check_scenario(sc.to_dict())["uncertainty"]
    assert back == d
    assert list(back) == list(d) and all(list(back[k]) == list(d[k]) for k in d if isinstance(d[k], dict))
    assert Uncertainty.from_dict(back) == u
