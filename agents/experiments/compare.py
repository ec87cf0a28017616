"""``quadhover compare``: every policy on identical seeded episodes of every scenario, one table.

Writes ``scorecard.md`` (per scenario: metric x policy, IQM [95 % CI]), ``scorecard.csv`` and
``scorecard.json`` (per episode), ``summary.json`` (the table's numbers) and the plots of
:mod:`agents.experiments.plots`, and prints the table. The first seed's flight of every policy is kept
(``trajectories/``) and played by ``replay_<scenario>.html``, linked from ``scorecard.md``.

Episodes are flown ``--chunk`` at a time (:func:`agents.training.evaluate.streamed_scores`) and the scorecards
written as they come, so memory does not grow with ``--episodes`` beyond the per-episode scores.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from quadhover_env.scenarios import SCENARIOS, SCORED_SCENARIOS
from quadhover_env.scoring import METRICS

from agents.training.atomic import atomic_write_json, atomic_write_text
from agents.training.config import parse_vehicle
from agents.training.errors import UserError
from agents.training.evaluate import scorecard_rows, scorecard_writer, seeds_for, streamed_scores
from agents.training.policies import check_policy_name, make_policy, nominal_params
from agents.training.run_folder import claimed_out
from agents.training.stats import format_estimate as fmt, stratified_iqm_ci
from agents.training.validation import (OUT, SEED_MAX, Rule, check_config, check_scenario, flag, integer, names_tuple,
                                        raises, register_rules)

from .plots import write_plots
from .replay import load_flights, save_compare_flights, write_replay

DEFAULT_POLICIES = ("pretrained", "pretrained-robust", "fuzzy", "fuzzy-tuned", "fuzzy-cascade", "pid", "lqr")
TABLE_METRICS = (
    "crashed", "rise_time", "settling_time", "overshoot", "steady_state_error", "iae", "itae",
    "gust_peak_deviation", "gust_recovery_time", "attitude_rms", "horizontal_drift", "control_effort",
    "action_smoothness",
)


@dataclass
class CompareConfig:
    """Compare policies on identical seeded episodes."""

    policies: tuple[str, ...] = DEFAULT_POLICIES
    """Policies: fuzzy, fuzzy-tuned, fuzzy-cascade, pid, lqr, pretrained, pretrained-robust, or paths to model .zip
    files."""
    scenarios: tuple[str, ...] = SCORED_SCENARIOS
    """Scenarios to run (default: the five scored ones; any name of quadhover_env.SCENARIOS)."""
    episodes: int = 20
    """Episodes per scenario; episode i is seeded seed + i for every policy."""
    seed: int = 0
    """Seed of the first episode."""
    vehicle: str = "ideal"
    """Vehicle flown by every policy: ideal, realistic or crazyflie (quadhover_env.VEHICLES); the PID, LQR and
    fuzzy controllers are built from its parameters."""
    bootstrap: int = 2000
    """Bootstrap resamples for the 95 % intervals."""
    out: str = ""
    """Output directory. Default runs/compare, or a fresh runs/compare-2, -3, ... if that one holds results (printed);
    a given one that holds results is refused unless --overwrite."""
    overwrite: bool = False
    """Replace the results in --out (all its files are removed first) instead of refusing."""
    plots: bool = True
    """Write the PNG plots."""
    chunk: int = 100
    """Episodes flown at once (one vector env each batch): memory grows with this, not with --episodes (only the
    scores of every episode and each policy's first flight are kept); see docs/runs.md for its effect on the
    last bits of the results."""


COMPARE_RULES: dict[str, Rule] = {
    "policies": names_tuple(check_policy_name, "policies"),
    "scenarios": names_tuple(check_scenario, "scenarios"),
    "episodes": integer(1),
    "seed": integer(0, SEED_MAX),
    "vehicle": raises(parse_vehicle, "a vehicle name"),
    "bootstrap": integer(1),
    "out": OUT,
    "overwrite": flag,
    "plots": flag,
    "chunk": integer(1, 100_000),
}
"""The checks of :class:`CompareConfig`'s fields (agents/training/validation.py)."""
register_rules(CompareConfig, COMPARE_RULES)


def summarize(results: dict, policies: list[str], scenarios: list[str], n_boot: int) -> dict:
    """{scenario: {metric: {policy: (iqm, low, high)}}}; ``crashed`` is a count, not an IQM."""
    summary: dict = {}
    for scen in scenarios:
        summary[scen] = {}
        for key in TABLE_METRICS:
            summary[scen][key] = {}
            for pol in policies:
                values = results[(pol, scen)][1][key]
                if key == "crashed":
                    summary[scen][key][pol] = (float(values.sum()), float(values.size), float("nan"))
                else:
                    summary[scen][key][pol] = stratified_iqm_ci([values], n_boot=n_boot)
    return summary


def markdown(summary: dict, policies: list[str], episodes: int) -> str:
    units = {m.key: m.unit for m in METRICS}
    lines = [f"IQM [95 % percentile-bootstrap CI, scipy.stats.bootstrap] over {episodes} seeded episodes per scenario "
             "(identical episodes for every policy); `crashed` counts episodes.", ""]
    for scen, table in summary.items():
        lines += [f"### {scen}", "", "| metric | " + " | ".join(policies) + " |",
                  "|---|" + "---:|" * len(policies)]
        for key, cells in table.items():
            if all(np.isnan(c[0]) for c in cells.values()):
                continue
            row = []
            for pol in policies:
                v, lo, hi = cells[pol]
                if key == "crashed":
                    row.append(f"{v:.0f}/{lo:.0f}")
                elif np.isnan(v) or (lo == hi == v):
                    row.append(fmt(v))
                else:
                    row.append(f"{fmt(v)} [{fmt(lo)}, {fmt(hi)}]")
            unit = f" ({units[key]})" if units.get(key) else ""
            lines.append(f"| {key}{unit} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


def write_replays(out: Path, results: dict, policies: list[str], scenarios: list[str], seed: int) -> str:
    """Keep every policy's flight of the first seed (``trajectories/``), write one replay page per scenario
    (``replay_<scenario>.html``, see :mod:`agents.experiments.replay`); returns the scorecard's lines linking them."""
    save_compare_flights(out, results, policies, scenarios, seed)
    links = []
    for scen in scenarios:
        name = f"replay_{scen}.html"
        write_replay(out / name, load_flights([str(out)], scenario=scen))
        links.append(f"[{scen}]({name})")
    return (f"Watch every policy fly seed {seed} in 3D (self-contained pages, open in a browser): "
            + " | ".join(links) + "\n\nAnother seed: `quadhover evaluate --policy P --scenario S --seed N "
            "--out runs/P` for each policy P, then `quadhover replay runs/P1 runs/P2 ... --out replay.html`.\n")


def run(cfg: CompareConfig) -> dict:
    """Check every field (agents/training/validation.py: unknown or repeated names too), then run in a claimed folder
    (agents/training/run_folder.py: a fresh or --overwrite'd one, locked)."""
    check_config(cfg)
    with claimed_out(cfg, "compare", "runs/compare") as cfg:
        return _run(cfg)


def _run(cfg: CompareConfig) -> dict:
    """Run the comparison and write every output; returns the summary."""
    for scen in cfg.scenarios:
        if scen not in SCENARIOS:
            raise UserError(f"unknown scenario {scen!r}; valid: {', '.join(SCENARIOS)}")
    for pol in cfg.policies:
        check_policy_name(pol)
    if cfg.bootstrap < 1:
        raise UserError(f"--bootstrap must be >= 1, got {cfg.bootstrap}")
    seeds = seeds_for(cfg.episodes, cfg.seed)
    try:
        vehicle = parse_vehicle(cfg.vehicle)
    except ValueError as e:
        raise UserError(str(e)) from None
    policies = {name: make_policy(name, nominal_params(vehicle)) for name in cfg.policies}
    start = time.perf_counter()
    out = Path(cfg.out)
    results = {}  # (policy, scenario) -> (its first episode's trajectory, every episode's scores)
    with scorecard_writer(out / "scorecard.csv", out / "scorecard.json") as write_rows:
        for scen in cfg.scenarios:
            for name, policy in policies.items():
                results[(name, scen)] = streamed_scores(policy, scen, seeds, cfg.chunk, 1, vehicle=vehicle)
                write_rows(scorecard_rows(results[(name, scen)][1], seeds, policy=name, scenario=scen))
    summary = summarize(results, list(cfg.policies), list(cfg.scenarios), cfg.bootstrap)
    table = markdown(summary, list(cfg.policies), cfg.episodes)
    atomic_write_json(out / "config.json", asdict(cfg))
    replays = write_replays(out, results, list(cfg.policies), list(cfg.scenarios), seeds[0])
    atomic_write_text(out / "scorecard.md", table + "\n" + replays)
    atomic_write_json(out / "summary.json", summary)
    if cfg.plots:
        write_plots(results, list(cfg.policies), list(cfg.scenarios), out)
    print(table)
    print(f"compared {len(cfg.policies)} policies x {len(cfg.scenarios)} scenarios x {cfg.episodes} episodes "
          f"in {time.perf_counter() - start:.1f} s; wrote {out}/")
    return summary
