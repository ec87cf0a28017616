"""``quadhover robustness`` and the perturbation specs."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

from agents.cli import main
from agents.experiments.perturbations import DEFAULT_GRID, parse_perturbation
from quadhover_env import SCENARIOS, VEHICLES
from quadhover_env.wind import StepGust

IDEAL = VEHICLES["ideal"]


def test_default_grid_has_every_row_the_benchmark_documents():
    grid = [parse_perturbation(s) for s in DEFAULT_GRID]
    families = {p.family for p in grid}
    assert {"nominal", "m", "inertia", "b", "thrust_to_weight", "motor_tau", "motor_tau_down", "delay_steps",
            "trim_roll", "ground_effect", "noise", "noise_tau", "updraft", "dryden", "vehicle"} <= families
    assert sorted(p.magnitude for p in grid if p.family == "m") == [0.8, 1.2, 1.5]
    assert sorted(p.magnitude for p in grid if p.family == "delay_steps") == [1, 3, 5]


def test_perturbations_change_the_vehicle_or_the_wind_as_specified():
    p = parse_perturbation("m*1.5")
    assert p.vehicle(IDEAL).params.m == pytest.approx(1.5 * IDEAL.params.m)
    assert p.vehicle(IDEAL).params.max_omega == IDEAL.params.max_omega  # the motor limit stays
    v = parse_perturbation("inertia*0.7").vehicle(IDEAL)
    assert (v.params.Ix, v.params.Iy, v.params.Iz) == pytest.approx((0.7 * 0.082, 0.7 * 0.0845, 0.7 * 0.1377))
    assert parse_perturbation("motor_tau=0.1").vehicle(IDEAL).params.motor_tau == 0.1
    assert parse_perturbation("delay_steps=5").vehicle(IDEAL).delay_steps == 5
    noisy = parse_perturbation("noise*2").vehicle(IDEAL)
    assert noisy.sensor.position == pytest.approx(2 * VEHICLES["realistic"].sensor.position)
    assert parse_perturbation("vehicle=realistic").vehicle(IDEAL) == VEHICLES["realistic"]
    combo = parse_perturbation("m*1.2+delay_steps=2").vehicle(IDEAL)
    assert combo.delay_steps == 2 and combo.params.m == pytest.approx(1.2 * IDEAL.params.m)
    up = parse_perturbation("updraft*3")
    assert up.applies_to(SCENARIOS["gust"]) and not up.applies_to(SCENARIOS["hover"])
    gust = up.scenario(SCENARIOS["gust"]).wind
    assert isinstance(gust, StepGust) and gust.speed == pytest.approx(3 * SCENARIOS["gust"].wind.speed)
    severe = parse_perturbation("dryden=severe")
    assert severe.scenario(SCENARIOS["turbulence"]).wind.intensity == "severe"
    assert not severe.applies_to(SCENARIOS["gust"])
    # other levels than the documented grid work the same way
    assert parse_perturbation("k*1.3").vehicle(IDEAL).params.k == pytest.approx(1.3 * IDEAL.params.k)
    assert parse_perturbation("k_flap=1e-5").vehicle(IDEAL).aero.k_flap == 1e-5


@pytest.mark.parametrize("spec, match", [
    ("mass*1.2", "unknown field 'mass'"),
    ("m", "FIELD\\*FACTOR"),
    ("m*abc", "not a number"),
    ("m*-1", ">= 0"),
    ("delay_steps=1.5", "whole number"),
    ("noise_tau*2", "takes a value"),
    ("noise=2", "takes a factor"),
    ("vehicle=shiny", "vehicle=NAME"),
    ("dryden=extreme", "dryden=light"),
])
def test_bad_perturbation_specs_name_the_problem(spec, match):
    with pytest.raises(ValueError, match=match):
        parse_perturbation(spec)


@pytest.mark.slow
def test_robustness_on_a_tiny_grid_writes_its_files(tmp_path, capsys):
    out = tmp_path / "rob"
    code = main(["robustness", "--policies", "pid", "fuzzy", "--scenarios", "hover", "gust",
                 "--grid", "nominal", "m*1.5", "delay_steps=3", "updraft*3", "noise*1", "--episodes", "3",
                 "--max-steps", "300", "--bootstrap", "50", "--out", str(out)])
    assert code == 0
    for name in ("robustness.md", "robustness.csv", "robustness.json", "summary.json", "config.json",
                 "degradation_m.png", "degradation_delay_steps.png"):
        assert (out / name).is_file(), name
    rows = list(csv.DictReader(open(out / "robustness.csv")))
    # hover: 4 perturbations (updraft n/a); gust: 5; x 2 policies x 3 episodes
    assert len(rows) == (4 + 5) * 2 * 3
    assert {r["perturbation"] for r in rows if r["scenario"] == "hover"} == {"nominal", "m*1.5", "delay_steps=3",
                                                                             "noise*1"}
    assert (out / "degradation_noise.png").is_file()
    md = (out / "robustness.md").read_text()
    assert "## hover" in md and "`m*1.5`" in md and "action_smoothness" in md
    summary = json.loads((out / "summary.json").read_text())
    assert summary["gust"]["crashed"]["m*1.5"]["pid"][1] == 3


def test_robustness_batches_equal_separate_runs(tmp_path):
    """Vehicles of a batch do not interact: a perturbation's episodes equal its own evaluate run."""
    from agents.experiments.robustness import RobustnessConfig, run_grid
    from agents.training.evaluate import evaluate_policy
    from agents.training.policies import make_policy

    cfg = RobustnessConfig(policies=("pid",), scenarios=("hover",), grid=("nominal", "m*1.2", "motor_tau=0.05"),
                           episodes=2, max_steps=200)
    results, _, _ = run_grid(cfg)
    heavy = dataclasses.replace(IDEAL, params=dataclasses.replace(IDEAL.params, m=IDEAL.params.m * 1.2))
    scen = dataclasses.replace(SCENARIOS["hover"], duration=2.0)
    _, alone = evaluate_policy(make_policy("pid"), scen, [0, 1], vehicle=heavy)
    np.testing.assert_array_equal(results[("pid", "hover", "m*1.2")]["iae"], alone["iae"])
    np.testing.assert_array_equal(results[("pid", "hover", "m*1.2")]["control_effort"], alone["control_effort"])


@pytest.mark.parametrize("args, match", [
    (["--grid", "mass*2"], "unknown field"),
    (["--policies", "nosuch"], "unknown policy"),
    (["--scenarios", "space"], "unknown scenario"),
    (["--vehicle", "shiny"], "unknown vehicle"),
    (["--grid", "nominal", "nominal"], "--grid: lists 'nominal' more than once"),
])
def test_robustness_bad_input_is_one_line_exit_2(args, match, capsys, tmp_path):
    assert main(["robustness", "--out", str(tmp_path / "x"), *args]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("command", ["train", "evaluate", "compare", "robustness"])
def test_every_command_takes_vehicle(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "--vehicle" in capsys.readouterr().out


# ---- specs the parser accepts but the vehicle or the wind refuses --------------------------------
@pytest.mark.parametrize("spec, vehicle, message", [
    ("k_d*2", "ideal", "k_d*2 changes nothing on the ideal vehicle (k_d = 0); use --vehicle realistic or an "
                       "absolute value k_d=..."),
    ("k_flap*0.5", "ideal", "k_flap*0.5 changes nothing on the ideal vehicle (k_flap = 0)"),
    ("m*1.1+hub_height*3", "ideal", "hub_height*3 changes nothing on the ideal vehicle (hub_height = 0)"),
    ("m*0", "ideal", "perturbation 'm*0': QuadParams.m must be a finite number > 0"),
    ("m*1e308", "ideal", "perturbation 'm*1e308': QuadParams.m must be a finite number > 0, got inf"),
    ("vehicle=realistic+m*1e308", "ideal", "perturbation 'vehicle=realistic+m*1e308': QuadParams.m must be"),
    ("b*1e-300", "ideal", "perturbation 'b*1e-300': QuadParams: this vehicle cannot hover"),
    ("updraft*1e308", "ideal", "perturbation 'updraft*1e308': StepGust.speed must be a finite number"),
    ("delay_steps=1e308", "ideal", "delay_steps must be a whole number of steps <= 1000"),
    ("thrust_to_weight=1.2", "ideal", "thrust_to_weight=1.2 asks for a thrust-to-weight of 1.2, below the ideal "
                                      "vehicle's floor of 1.5 (Vehicle.min_thrust_to_weight)"),
    ("m*1.2", "crazyflie", "m*1.2 gives a thrust-to-weight of 1.28, below the crazyflie vehicle's floor of 1.5"),
    ("ground_effect=on", "crazyflie", "ground_effect=on changes nothing on the crazyflie vehicle (its ground effect "
                                      "is on already); use ground_effect=off"),
    ("trim_roll=1.5", "ideal", "trim_roll=F is a fraction of the vehicle's maximum roll torque, 0 <= F < 1"),
    ("rotor_radius*2", "ideal", "its ground effect is off; add +ground_effect=on"),
    ("m*1", "ideal", "perturbation 'm*1' changes nothing on the ideal vehicle"),
    ("motor_tau_down*2", "ideal", "motor_tau_down*2 changes nothing on the ideal vehicle (motor_tau_down = 0); "
                                  "use --vehicle realistic or an absolute value motor_tau_down=..."),
])
def test_perturbations_that_cannot_be_flown_are_one_line_errors(spec, vehicle, message, capsys, tmp_path):
    out = tmp_path / "x"
    assert main(["robustness", "--grid", spec, "--vehicle", vehicle, "--policies", "pid", "--scenarios", "gust",
                 "--episodes", "1", "--max-steps", "3", "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()  # refused before the folder is claimed


def test_relative_aero_changes_apply_on_the_realistic_vehicle():
    realistic = VEHICLES["realistic"]
    assert parse_perturbation("k_d*2").vehicle(realistic, "realistic").aero.k_d == 2 * realistic.aero.k_d
    assert parse_perturbation("vehicle=realistic+hub_height*2").vehicle(IDEAL).aero.hub_height == \
        2 * realistic.aero.hub_height
    assert parse_perturbation("k_d=0.001").vehicle(IDEAL).aero.k_d == 0.001  # an absolute value on the ideal one


_NUMBERS = ("0", "-1", "1e308", "-1e308", "1e-300", "nan", "inf", "-inf", "0.5", "1", "2", "3", "1e6", "0.0001",
            "1e309", "abc", "", "on", "off", "0.99")
_FIELDS = ("m", "Ix", "Iy", "Iz", "inertia", "b", "k", "d", "drag_xy", "drag_z", "k_d", "k_z", "k_flap",
           "hub_height", "frame_drag_xy", "frame_drag_z", "k_h", "motor_tau", "motor_tau_down", "rotor_radius",
           "thrust_to_weight", "trim_roll", "trim_pitch", "ground_effect", "delay_steps", "noise", "noise_tau",
           "updraft", "dryden", "vehicle", "mass")


@pytest.mark.slow
def test_every_spec_runs_or_is_a_one_line_error(tmp_path_factory):
    """Hypothesis: any FIELD op NUMBER (and joins of two) runs, or exits 2 with one line; never a traceback."""
    import itertools

    from hypothesis import HealthCheck, given, settings, strategies as st

    number = st.one_of(st.sampled_from(_NUMBERS), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                       st.integers(-10, 2000).map(str))
    change = st.builds(lambda f, op, n: f"{f}{op}{n}", st.sampled_from(_FIELDS), st.sampled_from(("*", "=")), number)
    spec = st.one_of(change, st.builds(lambda a, b: f"{a}+{b}", change, change))
    counter = itertools.count()

    @settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
    @given(spec=spec, vehicle=st.sampled_from(("ideal", "realistic", "crazyflie")))
    def check(spec, vehicle):
        import contextlib
        import io

        out = tmp_path_factory.mktemp("spec") / str(next(counter))
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["robustness", "--grid", spec, "--vehicle", vehicle, "--policies", "pid", "--scenarios",
                         "gust", "--episodes", "1", "--max-steps", "3", "--no-plots", "--bootstrap", "10",
                         "--out", str(out)])
        lines = err.getvalue().strip().splitlines()
        assert code == 0 or (code == 2 and len(lines) == 1), (spec, code, lines)

    check()
