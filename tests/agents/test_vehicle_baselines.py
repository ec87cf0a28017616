"""``--vehicle`` reaches the controllers: every command that flies a vehicle builds the PID, LQR and fuzzy
controllers from that vehicle's nominal parameters (the Crazyflie: 136x lighter, x layout, lagging motors).

A controller built from the paper's parameters cannot even take off on the Crazyflie (it commands the
paper's 906 rad/s hover speed on a vehicle that needs 1986 rad/s), so a clean flight shows the wiring."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.cli import main
from agents.training.policies import make_policy, nominal_params
from quadhover_env import VEHICLES
from quadhover_env.params import QuadParams

CRAZYFLIE = VEHICLES["crazyflie"]


def test_nominal_params_are_the_named_vehicles_own():
    assert nominal_params("crazyflie") is CRAZYFLIE.params
    assert nominal_params(None) == QuadParams() == nominal_params("ideal")
    with pytest.raises(ValueError, match="crazyflie"):
        nominal_params("hummingbird")
    for name in ("pid", "lqr", "fuzzy", "fuzzy-tuned", "fuzzy-cascade"):
        assert make_policy(name, nominal_params("crazyflie")).params is CRAZYFLIE.params, name


def test_evaluate_flies_the_pid_built_for_the_crazyflie(tmp_path, capsys):
    """``quadhover evaluate --policy pid --vehicle crazyflie --episodes 1`` (the default scenario, gust)."""
    out = tmp_path / "ev"
    assert main(["evaluate", "--policy", "pid", "--vehicle", "crazyflie", "--episodes", "1", "--out", str(out)]) == 0
    assert "pid on gust (crazyflie vehicle): 1 episodes, 0 crashed" in capsys.readouterr().out
    (row,) = json.loads((out / "scorecard.json").read_text())
    assert row["crashed"] == 0.0 and row["overshoot"] < 1.0 and row["gust_peak_deviation"] < 0.06


def test_compare_builds_every_controller_for_the_crazyflie(tmp_path):
    out = tmp_path / "cmp"
    code = main(["compare", "--policies", "pid", "lqr", "--vehicle", "crazyflie", "--scenarios", "tilted",
                 "--episodes", "1", "--bootstrap", "20", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for name in ("pid", "lqr"):
        assert summary["tilted"]["crashed"][name][0] == 0, name
        assert summary["tilted"]["steady_state_error"][name][0] < 1e-3, name


def test_the_time_to_beat_reference_is_built_for_and_flown_on_its_vehicle():
    from agents.experiments.time_to_beat import reference_score

    s = reference_score("lqr", "crazyflie")
    assert s["crashes"] == 0 and s["peak"] < 0.3 and s["iae"] < 2.0


def test_the_sweeps_baselines_are_built_for_the_evaluation_vehicle(tmp_path):
    from agents.experiments.sweep.runner import score_baselines
    from agents.experiments.sweep.spec import parse_spec

    spec = parse_spec({"grid": {"seed": [0]}, "evaluation": {"scenarios": ["tilted"], "episodes": 1,
                                                             "vehicle": "crazyflie", "baselines": ["lqr"]}})
    (row,) = score_baselines(tmp_path, spec)["lqr"]
    assert row["crashed"] == 0.0 and np.isfinite(row["iae"]) and row["iae"] < 0.1
