"""The ``quadhover`` CLI's evaluate, compare and reproduce subcommands, and its user errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


def quadhover(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "agents.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


@pytest.mark.slow
def test_evaluate_smoke(tmp_path):
    out = tmp_path / "ev"
    r = quadhover("evaluate", "--policy", "fuzzy", "--scenario", "tilted", "--episodes", "2", "--seed", "3",
                  "--out", str(out))
    assert r.returncode == 0, r.stderr
    rows = json.loads((out / "scorecard.json").read_text())
    assert [row["seed"] for row in rows] == [3, 4] and {row["scenario"] for row in rows} == {"tilted"}
    assert json.loads((out / "config.json").read_text())["episodes"] == 2
    assert (out / "trajectories.npz").stat().st_size > 0


@pytest.mark.slow
def test_compare_smoke(tmp_path):
    out = tmp_path / "cmp"
    r = quadhover("compare", "--policies", "fuzzy", "lqr", "--scenarios", "gust", "--episodes", "1",
                  "--bootstrap", "50", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "### gust" in r.stdout and "| fuzzy | lqr |" in r.stdout
    table = (out / "scorecard.md").read_text()
    assert "gust_peak_deviation" in table
    summary = json.loads((out / "summary.json").read_text())
    fuzzy_peak, lqr_peak = (summary["gust"]["gust_peak_deviation"][p][0] for p in ("fuzzy", "lqr"))
    assert fuzzy_peak == pytest.approx(0.4, abs=0.02) and lqr_peak < fuzzy_peak
    assert (out / "altitude_gust.png").exists() and (out / "metrics.png").exists()


@pytest.mark.slow
def test_cli_flies_the_new_policies_by_name(tmp_path):
    """pretrained-robust (with its action history) and fuzzy-cascade, side by side, from the CLI."""
    out = tmp_path / "new"
    r = quadhover("compare", "--policies", "pretrained-robust", "fuzzy-cascade", "--scenarios", "turbulence",
                  "--episodes", "2", "--bootstrap", "50", "--out", str(out))
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert all(summary["turbulence"]["crashed"][p][0] == 0 for p in ("pretrained-robust", "fuzzy-cascade"))
    r = quadhover("evaluate", "--policy", "pretrained-robust", "--vehicle", "realistic", "--scenario", "tilted",
                  "--episodes", "1", "--out", str(tmp_path / "ev"))
    assert r.returncode == 0, r.stderr
    r = quadhover("evaluate", "--policy", "pretrained-robust", "--vehicle", "crazyflie", "--scenario", "hover",
                  "--episodes", "2", "--out", str(tmp_path / "cf"))
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "cf" / "config.json").read_text())["vehicle"] == "crazyflie"
    assert [row["duration"] > 0 for row in json.loads((tmp_path / "cf" / "scorecard.json").read_text())] == [True] * 2


@pytest.mark.slow
def test_reproduce_smoke(tmp_path):
    out = tmp_path / "rep"
    r = quadhover("reproduce", "--out", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "paper_vs_ours.json").read_text())
    assert data["paper"]["rise_time"] == 1.607
    assert data["gust_peak_altitude"]["fuzzy/paper"] == pytest.approx(1.4, abs=0.02)
    assert (out / "fig13_hover.png").exists() and (out / "fig14_gust.png").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, message",
    [
        (["evaluate", "--policy", "dqn"],
         "unknown policy 'dqn'; valid: fuzzy, fuzzy-tuned, fuzzy-cascade, pid, lqr, pretrained, pretrained-robust, "
         "pretrained-crazyflie"),
        (["evaluate", "--scenario", "storm"], "unknown scenario 'storm'; valid names: hover, gust"),
        (["evaluate", "--policy", "missing.zip"], "model file not found: missing.zip"),
        (["evaluate", "--episodes", "0"], "--episodes must be an integer >= 1, got 0"),
        (["compare", "--policies", "fuzzy", "sac"], "unknown policy 'sac'"),
        (["compare", "--scenarios", "hover", "storm"], "unknown scenario 'storm'"),
        (["evaluate", "--episodes", "many"], "not an integer: 'many'"),
    ],
)
def test_user_errors_exit_2_with_one_line(args, message, tmp_path):
    r = quadhover(*args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert message in r.stderr


@pytest.mark.slow
def test_corrupt_model_file_names_the_file(tmp_path):
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"PK\x03\x04 truncated")
    r = quadhover("evaluate", "--policy", str(bad), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and str(bad) in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_unwritable_out_is_a_one_line_error(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    r = quadhover("evaluate", "--policy", "lqr", "--scenario", "tilted", "--episodes", "1",
                  "--out", str(blocker / "sub"))
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_version_and_comma_separated_lists(tmp_path):
    from quadhover_env import __version__

    r = quadhover("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"quadhover {__version__}"
    out = tmp_path / "c"
    r = quadhover("compare", "--policies", "pid,lqr", "fuzzy", "--scenarios", "tilted", "--episodes", "1",
                  "--bootstrap", "50", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "config.json").read_text())["policies"] == ["pid", "lqr", "fuzzy"]
    r = quadhover("compare", "--policies", "pid,,lqr", "--out", str(tmp_path / "d"))
    assert r.returncode == 2 and "empty item" in r.stderr and "Traceback" not in r.stderr


def test_render_fps_is_the_control_rate():
    from quadhover_env.env import QuadHoverEnv
    from quadhover_env.scenarios import DT

    assert QuadHoverEnv.metadata["render_fps"] == 100 == round(1 / DT)
