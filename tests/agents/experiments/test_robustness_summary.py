"""benchmarks/robustness_summary.py: the per-vehicle table of docs/robustness_summary.md from a run's summary.json."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]


def _module():
    spec = importlib.util.spec_from_file_location("robustness_summary", REPO / "benchmarks" / "robustness_summary.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# summary.json's shape: scenario -> metric -> perturbation -> policy -> (value, n or low, high)
SUMMARY = {
    "gust": {"crashed": {"nominal": {"pid": [0.0, 20.0], "ppo": [3.0, 20.0]},
                         "m*0.8": {"pid": [0.0, 20.0], "ppo": [0.0, 20.0]}},
             "iae": {"nominal": {"pid": [0.98765, 0.9, 1.1], "ppo": [2.0, 1.0, 3.0]},
                     "m*0.8": {"pid": [1.04, 1.0, 1.1], "ppo": [0.123456, 0.1, 0.2]}}},
    "turbulence": {"crashed": {"nominal": {"pid": [1.0, 20.0], "ppo": [0.0, 20.0]},
                               "m*0.8": {"pid": [0.0, 20.0], "ppo": [2.0, 20.0]},
                               "dryden=severe": {"pid": [5.0, 20.0], "ppo": [7.0, 20.0]}}},
}


def test_cells_are_gust_crashes_or_the_gust_iae_and_the_totals_count_every_scenario():
    lines = _module().table(SUMMARY)
    assert lines[0] == "| perturbation | pid | ppo |"
    assert lines[2] == "| `nominal` | 0 · 0.988 | **3** |"  # crashed: bold count; else 0 and the IQM, 3 digits
    assert lines[3] == "| `m*0.8` | 0 · 1.04 | 0 · 0.123 |"
    assert lines[4] == "| `dryden=severe` | turbulence: 5 | turbulence: 7 |"  # flown on turbulence only
    assert lines[5] == "| **all cells: crashed episodes of 100** | 6 | 12 |"  # 5 cells x 20 episodes


def test_the_command_prints_one_table_per_run(tmp_path):
    for name, vehicle in (("a", "ideal"), ("b", "crazyflie")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps(SUMMARY))
        (tmp_path / name / "config.json").write_text(json.dumps({"vehicle": vehicle}))
    out = subprocess.run([sys.executable, str(REPO / "benchmarks" / "robustness_summary.py"), str(tmp_path / "a"),
                          str(tmp_path / "b")], capture_output=True, text=True, check=True).stdout
    assert out.count("| perturbation | pid | ppo |") == 2
    assert out.index("### `ideal`") < out.index("### `crazyflie`")
