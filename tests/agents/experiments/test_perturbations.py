"""The perturbation specs of the new vehicle effects: each changes exactly its field(s) of the vehicle, on every
base vehicle, or is refused naming the spec; the default grid per base vehicle; the robustness run on the
Crazyflie, with its policies built for the base vehicle."""

from __future__ import annotations

import csv
import dataclasses
import math

import pytest

from agents.cli import main
from agents.experiments import robustness
from agents.experiments.perturbations import (DEFAULT_GRID, base_magnitude, default_grid, max_torque,
                                              parse_perturbation)
from quadhover_env import SCENARIOS, VEHICLES

IDEAL, REALISTIC, CRAZYFLIE = VEHICLES["ideal"], VEHICLES["realistic"], VEHICLES["crazyflie"]
ROBUSTNESS_SCENARIOS = [SCENARIOS[s] for s in robustness.ROBUSTNESS_SCENARIOS]
_TAUS = ("noise_tau_position", "noise_tau_angle", "noise_tau_velocity", "noise_tau_rate")


def changed(spec: str, name: str) -> dict[str, float]:
    """{column: new value} of the vehicle description columns the spec changes on the preset ``name``."""
    base = VEHICLES[name].describe()
    new = parse_perturbation(spec).vehicle(VEHICLES[name], name).describe()
    return {k: v for k, v in new.items() if v != base[k]}


def omega_max_for(thrust_to_weight: float, params) -> float:
    return math.sqrt(thrust_to_weight * params.m * params.g / (4 * params.b))


# every max roll torque by hand: "+" has one rotor on each side at d, "x" two at d / sqrt(2)
IDEAL_MAX_ROLL = IDEAL.params.d * IDEAL.params.b * IDEAL.params.max_omega ** 2
CF_MAX_ROLL = 2 * CRAZYFLIE.params.d / math.sqrt(2) * CRAZYFLIE.params.b * CRAZYFLIE.params.max_omega ** 2


@pytest.mark.parametrize("spec, name, expected", [
    ("thrust_to_weight=2", "ideal", {"omega_max": omega_max_for(2, IDEAL.params)}),
    ("thrust_to_weight=2", "crazyflie", {"omega_max": omega_max_for(2, CRAZYFLIE.params)}),
    ("thrust_to_weight*0.5", "ideal", {"omega_max": IDEAL.params.max_omega * math.sqrt(0.5)}),
    ("thrust_to_weight=1.5", "realistic", {"omega_max": omega_max_for(1.5, REALISTIC.params)}),
    ("motor_tau_down=0.1", "ideal", {"motor_tau_down": 0.1}),  # a lag on the way down only
    ("motor_tau_down*2", "crazyflie", {"motor_tau_down": 2 * CRAZYFLIE.params.motor_tau_down}),
    ("motor_tau_down*2", "realistic", {"motor_tau_down": 0.15}),
    ("motor_tau*2", "crazyflie", {"motor_tau": 2 * CRAZYFLIE.params.motor_tau}),  # its own spin-down one stays
    ("trim_roll=0.05", "ideal", {"trim_torque_x": 0.05 * IDEAL_MAX_ROLL}),
    ("trim_roll=0.05", "crazyflie", {"trim_torque_x": 0.05 * CF_MAX_ROLL}),
    ("trim_pitch=0.1", "ideal", {"trim_torque_y": 0.1 * IDEAL_MAX_ROLL}),  # Ix, Iy aside, + is symmetric
    ("ground_effect=on", "ideal", {"ground_effect": 1.0}),
    ("ground_effect=off", "crazyflie", {"ground_effect": 0.0}),
    ("noise_tau=0.5", "realistic", {"noise_tau_velocity": 0.5, "noise_tau_rate": 0.5}),  # the others are 0.5
    ("noise_tau=0", "realistic", {"noise_tau_position": 0.0, "noise_tau_angle": 0.0, "noise_tau_velocity": 0.0}),
    ("noise_tau=2", "ideal", {**{k: v for k, v in REALISTIC.describe().items() if k.startswith("noise_") and v},
                              **dict.fromkeys(_TAUS, 2.0)}),
    ("rotor_radius*2+ground_effect=on", "ideal", {"rotor_radius": 0.33, "ground_effect": 1.0}),
    ("frame_drag_xy=0.01", "ideal", {"frame_drag_xy": 0.01}),
    ("k_h=1e-5", "crazyflie", {"k_h": 1e-5}),
    ("hub_height=0.01", "crazyflie", {"hub_height": 0.01}),  # the discs' height above the ground
])
def test_each_spec_changes_exactly_its_field(spec, name, expected):
    got = changed(spec, name)
    assert got.keys() == expected.keys()
    for key, value in expected.items():
        assert got[key] == pytest.approx(value, rel=1e-12), key


def test_changes_apply_left_to_right():
    assert changed("vehicle=realistic+frame_drag_z=0.02", "ideal") == {**changed("vehicle=realistic", "ideal"),
                                                                       "frame_drag_z": 0.02}
    assert changed("m*1.2+thrust_to_weight=2", "ideal")["omega_max"] == pytest.approx(
        omega_max_for(2, dataclasses.replace(IDEAL.params, m=1.2 * IDEAL.params.m)), rel=1e-12)


def test_thrust_to_weight_is_the_ratio_asked_for_and_never_below_it():
    for name, base in VEHICLES.items():
        for ratio in (1.5, 2.5, 3.3):
            v = parse_perturbation(f"thrust_to_weight={ratio}").vehicle(base, name)
            assert ratio <= v.thrust_to_weight == pytest.approx(ratio, rel=1e-12)
            assert (v.params.m, v.params.b) == (base.params.m, base.params.b)


def test_correlated_noise_on_a_noise_free_vehicle_is_the_realistic_noise_correlated():
    v = parse_perturbation("noise_tau=1").vehicle(IDEAL, "ideal")
    assert v.sensor == dataclasses.replace(REALISTIC.sensor, tau_position=1.0, tau_angle=1.0, tau_velocity=1.0,
                                           tau_rate=1.0)
    both = parse_perturbation("noise*2+noise_tau=0.2").vehicle(CRAZYFLIE, "crazyflie").sensor
    assert both.position == 2 * REALISTIC.sensor.position and both.tau_rate == 0.2


def test_the_trim_torque_is_a_fraction_of_the_vehicles_own_maximum():
    assert max_torque(IDEAL.params, 0) == pytest.approx(IDEAL_MAX_ROLL, rel=1e-12)
    assert max_torque(CRAZYFLIE.params, 1) == pytest.approx(CF_MAX_ROLL, rel=1e-12)
    # the centre-of-mass offsets the docs quote for trim_roll=0.05: 9 mm on the ideal vehicle, 1.2 mm on the CF
    assert 0.05 * IDEAL_MAX_ROLL / IDEAL.params.weight == pytest.approx(9.1e-3, abs=1e-4)
    assert 0.05 * CF_MAX_ROLL / CRAZYFLIE.params.weight == pytest.approx(1.25e-3, abs=1e-4)


@pytest.mark.parametrize("spec, name, match", [
    ("thrust_to_weight=1.2", "ideal", "asks for a thrust-to-weight of 1.2, below the ideal vehicle's floor of 1.5"),
    ("thrust_to_weight*0.5", "crazyflie", "below the crazyflie vehicle's floor of 1.5"),
    ("m*1.5", "crazyflie", "m\\*1.5 gives a thrust-to-weight of 1.02, below the crazyflie vehicle's floor"),
    ("b*0.8", "crazyflie", "thrust-to-weight of 1.23"),
    ("ground_effect=on", "crazyflie", r"its ground effect is on already\); use ground_effect=off"),
    ("ground_effect=off", "ideal", r"its ground effect is off already\); use ground_effect=on"),
    ("vehicle=realistic+ground_effect=on", "crazyflie", "nothing on the realistic vehicle"),
    ("rotor_radius=0.1", "ideal", "ground effect is off; add \\+ground_effect=on"),
    ("hub_height=0.1", "ideal", "k_d = k_z = k_flap = k_h = 0, ground effect off"),
    ("frame_drag_xy*2", "ideal", "frame_drag_xy = 0"),
    ("motor_tau*2", "ideal", "motor_tau = 0"),
    ("thrust_to_weight=2", "realistic", "changes nothing on the realistic vehicle"),
    ("m*1.5", "realistic", "m\\*1.5 gives a thrust-to-weight of 1.33, below the realistic vehicle's floor"),
    ("motor_tau_down=0", "ideal", "changes nothing on the ideal vehicle"),  # 0 is what None means there
    ("trim_roll=0", "crazyflie", "changes nothing on the crazyflie vehicle"),
    ("vehicle=realistic", "realistic", "changes nothing on the realistic vehicle"),
])
def test_a_spec_that_changes_nothing_or_too_much_is_refused(spec, name, match):
    with pytest.raises(ValueError, match=match) as e:
        parse_perturbation(spec).vehicle(VEHICLES[name], name)
    assert str(e.value).startswith(f"perturbation {spec!r}")
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("spec, match", [
    ("trim_roll=1", "0 <= F < 1"),
    ("trim_pitch*0.1", "trim_pitch takes a value"),
    ("ground_effect=yes", "use ground_effect=on or ground_effect=off"),
    ("ground_effect*2", "use ground_effect=on"),
    ("noise_tau*2", "noise_tau takes a value"),
    ("noise_tau=-1", ">= 0"),
    ("thrust_to_weight=0", "thrust_to_weight must be > 0"),
    ("motor_tau_down=abc", "not a number"),
])
def test_bad_new_specs_name_the_problem(spec, match):
    with pytest.raises(ValueError, match=match):
        parse_perturbation(spec)


def test_magnitudes_and_where_the_base_vehicle_sits_on_each_axis():
    assert parse_perturbation("ground_effect=on").magnitude == 1.0
    assert parse_perturbation("ground_effect=off").magnitude == 0.0
    assert parse_perturbation("trim_roll=0.05").magnitude == 0.05
    assert parse_perturbation("thrust_to_weight=2").magnitude == 2.0
    assert base_magnitude("motor_tau", "=", CRAZYFLIE) == CRAZYFLIE.params.motor_tau
    assert base_magnitude("motor_tau_down", "=", REALISTIC) == 0.075
    assert base_magnitude("motor_tau_down", "=", IDEAL) == 0.0
    assert base_magnitude("thrust_to_weight", "=", IDEAL) == pytest.approx(IDEAL.thrust_to_weight)
    assert base_magnitude("ground_effect", "=", CRAZYFLIE) == 1.0
    assert base_magnitude("noise", "*", IDEAL) == 0.0 and base_magnitude("noise", "*", REALISTIC) == 1.0
    assert base_magnitude("noise_tau", "=", IDEAL) is None  # no noise: not a correlation time of 0
    assert base_magnitude("noise_tau", "=", REALISTIC) is None  # its groups' correlation times differ
    assert base_magnitude("noise_tau", "=", parse_perturbation("noise_tau=0.3").vehicle(IDEAL)) == 0.3
    assert base_magnitude("m", "*", CRAZYFLIE) == 1.0 and base_magnitude("vehicle", "=", IDEAL) is None


def test_the_default_grid_of_each_base_vehicle():
    kept, left_out = default_grid(IDEAL, "ideal", ROBUSTNESS_SCENARIOS)
    assert [spec for spec, _ in left_out] == ["ground_effect=off"]
    assert kept == tuple(s for s in DEFAULT_GRID if s != "ground_effect=off")
    kept, left_out = default_grid(CRAZYFLIE, "crazyflie", ROBUSTNESS_SCENARIOS)
    why = dict(left_out)
    assert list(why) == ["m*1.2", "m*1.5", "b*0.9", "b*0.8", "ground_effect=on", "vehicle=realistic"]
    assert "thrust-to-weight of 1.28" in why["m*1.2"] and "already" in why["ground_effect=on"]
    assert {"thrust_to_weight=2", "trim_roll=0.1", "ground_effect=off", "noise_tau=1", "m*0.8"} <= set(kept)
    kept, left_out = default_grid(REALISTIC, "realistic", ROBUSTNESS_SCENARIOS)
    assert {"motor_tau=0.05", "noise*1", "vehicle=realistic"} <= {spec for spec, _ in left_out}  # its own numbers
    for name, base in VEHICLES.items():  # every row kept builds on its base vehicle and changes it
        for spec in default_grid(base, name, ROBUSTNESS_SCENARIOS)[0]:
            p = parse_perturbation(spec)
            assert spec == "nominal" or not p.changes_vehicle or p.vehicle(base, name) != base


def test_robustness_builds_the_policies_for_the_base_vehicle(monkeypatch):
    built = []

    def make_policy(name, params=None):
        built.append((name, params))
        return real_make_policy(name, params)

    real_make_policy = robustness.make_policy
    monkeypatch.setattr(robustness, "make_policy", make_policy)
    cfg = robustness.RobustnessConfig(policies=("pid", "lqr"), scenarios=("hover",), vehicle="crazyflie",
                                      grid=("nominal", "m*0.8", "thrust_to_weight=2"), episodes=1, max_steps=3)
    results, _, _ = robustness.run_grid(cfg)
    assert built == [("pid", CRAZYFLIE.params), ("lqr", CRAZYFLIE.params)]  # once each, not per perturbed row
    assert len(results) == 2 * 3


def test_robustness_on_the_crazyflie_with_the_default_grid(tmp_path, capsys):
    out = tmp_path / "cf"
    assert main(["robustness", "--vehicle", "crazyflie", "--policies", "pid", "--scenarios", "hover", "--episodes",
                 "1", "--max-steps", "5", "--bootstrap", "5", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "the default grid less 6 rows the crazyflie vehicle does not fly (m*1.2, m*1.5, b*0.9, b*0.8, " \
           "ground_effect=on, vehicle=realistic" in printed
    rows = list(csv.DictReader(open(out / "robustness.csv")))
    flown = {r["perturbation"] for r in rows}
    assert flown == set(default_grid(CRAZYFLIE, "crazyflie", [SCENARIOS["hover"]])[0]) - {"updraft*2", "updraft*3",
                                                                                              "dryden=severe"}
    md = (out / "robustness.md").read_text()
    assert "base vehicle `crazyflie`" in md and "* `m*1.5`: m*1.5 gives a thrust-to-weight of 1.02" in md
    for family in ("thrust_to_weight", "trim_roll", "ground_effect", "motor_tau_down", "noise_tau"):
        assert (out / f"degradation_{family}.png").is_file(), family


def test_robustness_on_the_crazyflie_refuses_a_row_it_cannot_fly(tmp_path, capsys):
    out = tmp_path / "cf"
    assert main(["robustness", "--vehicle", "crazyflie", "--grid", "nominal", "m*1.5", "--policies", "pid",
                 "--scenarios", "hover", "--episodes", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "--grid: perturbation 'm*1.5': m*1.5 gives a thrust-to-weight of 1.02" in err
    assert not out.exists()
