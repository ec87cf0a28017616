"""``quadhover robustness``: every policy on the same seeded episodes under a grid of perturbations.

For each scenario, policy and perturbation (:mod:`agents.experiments.perturbations`, default
:data:`~agents.experiments.perturbations.DEFAULT_GRID`, less the rows the base vehicle cannot fly or that change
nothing on it: :func:`~agents.experiments.perturbations.default_grid`, listed in robustness.md) the same
``--episodes`` seeds are flown; the policies are never told the perturbation (each is built once, from the base
vehicle's QuadParams). All perturbations that change only the vehicle fly in one batch (one vector env whose
copies carry different vehicles, one kernel call per step); a wind change is one more batch.

Writes to ``--out``:

| file | what |
|------|------|
| ``robustness.md`` | per scenario and metric: perturbation x policy (crashes k/E; IQM [95 % CI]) |
| ``robustness.csv``, ``robustness.json`` | one row per episode: perturbation, scenario, policy, seed, metrics |
| ``summary.json`` | the tables' numbers |
| ``degradation_<family>.png`` | altitude IAE vs magnitude per scenario, a line per policy, crashes marked |
| ``config.json`` | the run's configuration |
"""

from __future__ import annotations

import functools
import time
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from quadhover_env import SCENARIOS, Scenario, get_vehicle
from quadhover_env.rollout import rollout
from quadhover_env.scoring import METRICS, score

from agents.training.atomic import atomic_write, atomic_write_json, atomic_write_text
from agents.training.config import parse_vehicle
from agents.training.errors import UserError
from agents.training.evaluate import batches, concat_scores, scorecard_writer, seeds_for
from agents.training.plotting import pyplot
from agents.training.policies import check_policy_name, make_policy
from agents.training.run_folder import claimed_out
from agents.training.stats import format_estimate as fmt, stratified_iqm_ci
from agents.training.validation import (OUT, SEED_MAX, Rule, check_config, check_scenario, flag, integer, names_tuple,
                                        raises, register_rules)

from .perturbations import (DEFAULT_GRID, Perturbation, base_magnitude, check_perturbation, default_grid,
                            parse_perturbation)

DEFAULT_POLICIES = ("pretrained", "pretrained-robust", "fuzzy", "fuzzy-tuned", "fuzzy-cascade", "pid", "lqr")
ROBUSTNESS_SCENARIOS = ("hover", "gust", "tilted", "turbulence")
TABLE_METRICS = ("crashed", "iae", "gust_peak_deviation", "control_effort", "action_smoothness")
"""The tables of robustness.md (gust_peak_deviation only where the scenario has a gust window)."""


@dataclass
class RobustnessConfig:
    """Every policy on identical seeded episodes under each perturbation of a grid."""

    policies: tuple[str, ...] = DEFAULT_POLICIES
    """Policies: fuzzy, fuzzy-tuned, fuzzy-cascade, pid, lqr, pretrained, pretrained-robust, or paths to model .zip
    files."""
    scenarios: tuple[str, ...] = ROBUSTNESS_SCENARIOS
    """Scenarios to run."""
    grid: tuple[str, ...] = DEFAULT_GRID
    """Perturbations (agents/experiments/perturbations.py), joined by + to combine: nominal; FIELD*F or FIELD=V
    of a vehicle number (m, inertia, b, k, d, drags, motor_tau, motor_tau_down, rotor_radius, k_d, k_flap, ...);
    thrust_to_weight=R or *F (via omega_max); trim_roll=F, trim_pitch=F (a constant torque, F x the vehicle's
    maximum torque about that axis); ground_effect=on|off; delay_steps=N; noise*F (the realistic sensor noise x
    F); noise_tau=T (that noise correlated over T s); updraft*F; dryden=I; vehicle=NAME. The default grid
    leaves out (and lists) the rows the base vehicle cannot fly or that change nothing on it."""
    vehicle: str = "ideal"
    """Base vehicle the perturbations are applied to and the policies are built for (ideal, realistic or
    crazyflie)."""
    episodes: int = 20
    """Episodes per scenario and perturbation; episode i is seeded seed + i for every policy."""
    seed: int = 0
    """Seed of the first episode."""
    max_steps: int = 0
    """Cut every episode at this many steps (0: the scenario's duration); for quick looks."""
    bootstrap: int = 1000
    """Bootstrap resamples for the 95 % intervals."""
    out: str = ""
    """Output directory. Default runs/robustness, or a fresh runs/robustness-2, -3, ... if that one holds results
    (printed); a given one that holds results is refused unless --overwrite."""
    overwrite: bool = False
    """Replace the results in --out (all its files are removed first) instead of refusing."""
    plots: bool = True
    """Write the degradation plots."""
    chunk: int = 100
    """Seeds flown at once (each batch flies every perturbation of a scenario on them): memory grows with this
    and the grid, not with --episodes; see docs/runs.md for its effect on the last bits of the results."""


ROBUSTNESS_RULES: dict[str, Rule] = {
    "policies": names_tuple(check_policy_name, "policies"),
    "scenarios": names_tuple(check_scenario, "scenarios"),
    "grid": names_tuple(parse_perturbation, "perturbations"),
    "vehicle": raises(parse_vehicle, "a vehicle name"),
    "episodes": integer(1),
    "seed": integer(0, SEED_MAX),
    "max_steps": integer(0),
    "bootstrap": integer(1),
    "out": OUT,
    "overwrite": flag,
    "plots": flag,
    "chunk": integer(1, 100_000),
}
"""The checks of :class:`RobustnessConfig`'s fields (agents/training/validation.py)."""
register_rules(RobustnessConfig, ROBUSTNESS_RULES)


def _grid_specs(cfg: RobustnessConfig) -> tuple[tuple[str, ...], tuple[tuple[str, str], ...]]:
    """The specs to fly and the (spec, why) of the default grid's rows left out on the base vehicle (none for
    a ``--grid`` of one's own: a row it cannot fly is an error)."""
    if tuple(cfg.grid) != DEFAULT_GRID:
        return tuple(cfg.grid), ()
    return default_grid(get_vehicle(cfg.vehicle), cfg.vehicle, [SCENARIOS[s] for s in cfg.scenarios])


def _validate(cfg: RobustnessConfig) -> tuple[list[Perturbation], list[str]]:
    for scen in cfg.scenarios:
        if scen not in SCENARIOS:
            raise UserError(f"unknown scenario {scen!r}; valid: {', '.join(SCENARIOS)}")
    if len(set(cfg.scenarios)) != len(cfg.scenarios) or len(set(cfg.policies)) != len(cfg.policies):
        raise UserError("a scenario or policy is listed twice")
    for pol in cfg.policies:
        check_policy_name(pol)
    try:
        parse_vehicle(cfg.vehicle)
        grid = [parse_perturbation(s) for s in cfg.grid]
    except ValueError as e:
        raise UserError(str(e)) from None
    if not grid:
        raise UserError("--grid is empty; give at least one perturbation (e.g. nominal)")
    grid = [parse_perturbation(s) for s in _grid_specs(cfg)[0]]  # the default grid: the rows the base vehicle flies
    if len({p.spec for p in grid}) != len(grid):
        raise UserError("--grid lists a perturbation twice")
    base = get_vehicle(cfg.vehicle)
    for p in grid:  # every perturbed vehicle and wind is built (and checked) before anything flies
        try:
            check_perturbation(p, base, cfg.vehicle, [SCENARIOS[s] for s in cfg.scenarios])
        except ValueError as e:
            raise UserError(f"--grid: {e}") from None
    if cfg.bootstrap < 1 or cfg.max_steps < 0:
        raise UserError("--bootstrap must be >= 1 and --max-steps >= 0")
    return grid, list(cfg.scenarios)


def _batches(grid: list[Perturbation], scenario: Scenario) -> list[tuple[Scenario, list[Perturbation]]]:
    """Group the applicable perturbations by the scenario they fly (vehicle-only ones share one batch)."""
    groups: dict[Scenario, list[Perturbation]] = defaultdict(list)
    for p in grid:
        if p.applies_to(scenario):
            groups[p.scenario(scenario)].append(p)
    return list(groups.items())


def run_grid(cfg: RobustnessConfig, write_rows=None) -> tuple[dict, list[dict], list[Perturbation]]:
    """Fly the grid; returns ({(policy, scenario, spec): scores}, per-episode rows, grid).

    The seeds are flown ``cfg.chunk`` at a time (each batch: every perturbation of the group on them), and only
    the scores are kept, so memory does not grow with ``episodes``. With ``write_rows`` the rows are handed to
    it as they come (and the returned list is empty)."""
    grid, scenarios = _validate(cfg)
    seeds = seeds_for(cfg.episodes, cfg.seed)
    base = get_vehicle(cfg.vehicle)
    policies = {name: make_policy(name, base.params) for name in cfg.policies}  # for the nominal vehicle
    results: dict = {}
    rows: list[dict] = []
    emit = write_rows if write_rows is not None else rows.extend
    for scen_name in scenarios:
        for scen, perts in _batches(grid, SCENARIOS[scen_name]):
            vehicle_of = {p.spec: p.vehicle(base, cfg.vehicle) for p in perts}
            try:
                scen.resolve_vehicle(vehicle_of[perts[0].spec])
                for v in vehicle_of.values():
                    v.params.max_omega  # noqa: B018  (a QuadParams is validated on construction)
            except ValueError as e:
                raise UserError(str(e)) from None
            for name, policy in policies.items():
                parts: dict[str, list] = {p.spec: [] for p in perts}
                for batch in batches(seeds, cfg.chunk):
                    vehicles = [vehicle_of[p.spec] for p in perts for _ in batch]
                    traj = rollout(policy, scen, batch * len(perts), max_steps=cfg.max_steps or None,
                                   vehicle=vehicles)
                    scores = score(traj)
                    del traj
                    for j, p in enumerate(perts):
                        parts[p.spec].append({k: np.asarray(v)[j * len(batch):(j + 1) * len(batch)]
                                              for k, v in scores.items()})
                    del scores
                for p in perts:
                    part = concat_scores(parts.pop(p.spec))
                    results[(name, scen_name, p.spec)] = part
                    batch_rows = []
                    for i, seed in enumerate(seeds):
                        row = {"perturbation": p.spec, "family": p.family, "magnitude": p.magnitude,
                               "scenario": scen_name, "policy": name, "seed": seed}
                        row.update({m.key: float(part[m.key][i]) for m in METRICS})
                        row["termination"] = str(part["termination"][i])
                        batch_rows.append(row)
                    emit(batch_rows)
    return results, rows, grid


def summarize(results: dict, cfg: RobustnessConfig, grid: list[Perturbation]) -> dict:
    """{scenario: {metric: {perturbation: {policy: (value, low, high)}}}}; crashes as (count, n, nan)."""
    out: dict = {}
    for scen in cfg.scenarios:
        out[scen] = {}
        for key in TABLE_METRICS:
            table: dict = {}
            for p in grid:
                cells = {}
                for pol in cfg.policies:
                    scores = results.get((pol, scen, p.spec))
                    if scores is None:
                        continue
                    v = scores[key]
                    cells[pol] = (float(v.sum()), float(v.size), float("nan")) if key == "crashed" \
                        else stratified_iqm_ci([v], n_boot=cfg.bootstrap, seed=cfg.seed)
                if cells:
                    table[p.spec] = cells
            if any(not np.isnan(c[0]) for cells in table.values() for c in cells.values()):
                out[scen][key] = table
    return out


def _rows(n: int) -> str:
    return f"{n} row" if n == 1 else f"{n} rows"


def markdown(summary: dict, cfg: RobustnessConfig) -> str:
    units = {m.key: m.unit for m in METRICS}
    descr = {m.key: m.description for m in METRICS}
    lines = [f"# Robustness: {len(cfg.policies)} policies, base vehicle `{cfg.vehicle}`, "
             f"{cfg.episodes} seeded episodes per cell (seeds {cfg.seed}..{cfg.seed + cfg.episodes - 1}, "
             "the same for every policy and perturbation)", "",
             "Crashes count episodes; other cells are IQM [95 % percentile-bootstrap CI] over the episodes "
             "(crashed episodes scored on the samples they have). The policies are never told the perturbation.", ""]
    left_out = _grid_specs(cfg)[1]
    if left_out:
        lines += [f"The default grid less {_rows(len(left_out))} the `{cfg.vehicle}` vehicle does not fly:", "",
                  *(f"* `{spec}`: {why}" for spec, why in left_out), ""]
    for scen, tables in summary.items():
        lines += [f"## {scen}", ""]
        for key, table in tables.items():
            unit = f" ({units[key]})" if units.get(key) else ""
            lines += [f"### {key}{unit}: {descr[key]}", "",
                      "| perturbation | " + " | ".join(cfg.policies) + " |", "|---|" + "---:|" * len(cfg.policies)]
            for spec, cells in table.items():
                row = []
                for pol in cfg.policies:
                    v, lo, hi = cells.get(pol, (np.nan, np.nan, np.nan))
                    if key == "crashed":
                        row.append(f"**{v:.0f}/{lo:.0f}**" if v > 0 else f"{v:.0f}/{lo:.0f}")
                    elif np.isnan(v) or lo == hi == v:
                        row.append(fmt(v))
                    else:
                        row.append(f"{fmt(v)} [{fmt(lo)}, {fmt(hi)}]")
                lines.append(f"| `{spec}` | " + " | ".join(row) + " |")
            lines.append("")
    return "\n".join(lines)


_AXIS_LABELS = {
    ("motor_tau", "="): "motor time constant (s)",
    ("motor_tau_down", "="): "motor spin-down time constant (s)",
    ("delay_steps", "="): "delay (steps of 10 ms)",
    ("thrust_to_weight", "="): "thrust-to-weight ratio",
    ("trim_roll", "="): "roll trim torque (x max roll torque)",
    ("trim_pitch", "="): "pitch trim torque (x max pitch torque)",
    ("ground_effect", "="): "ground effect (0 off, 1 on)",
    ("noise", "*"): "sensor noise (x realistic preset)",
    ("noise_tau", "="): "sensor noise correlation time (s)",
    ("updraft", "*"): "step gust speed (x the scenario's)",
    ("dryden", "="): "Dryden W20 (x moderate)",
}
"""x-axis labels of the degradation plots, by (family, op); others read "FIELD (x nominal)" or "FIELD (value)"."""


def _axis_label(family: str, op: str | None) -> str:
    if op is None:  # factors and values mixed on one axis
        return f"{family} (factor or value)"
    return _AXIS_LABELS.get((family, op)) or f"{family} ({'x nominal' if op == '*' else 'value'})"


def degradation_plots(summary: dict, cfg: RobustnessConfig, grid: list[Perturbation], out: Path) -> list[Path]:
    """One PNG per perturbation family: IAE (IQM) vs magnitude per scenario, a line per policy; crashes marked."""
    plt = pyplot()
    base = get_vehicle(cfg.vehicle)
    nominal = next((p for p in grid if p.family == "nominal"), None)
    families: dict[str, list[Perturbation]] = defaultdict(list)
    for p in grid:
        if p.family != "nominal" and len(p.changes) == 1 and np.isfinite(p.magnitude):
            families[p.family].append(p)
    written = []
    for family, perts in families.items():
        scens = [s for s in cfg.scenarios if any(p.spec in summary[s].get("iae", {}) for p in perts)]
        if not scens:
            continue
        ops = {p.changes[0].op for p in perts}
        op = ops.pop() if len(ops) == 1 else None
        at_nominal = base_magnitude(family, op, base) if op else None  # the nominal row's x (None: not on the axis)
        label = _axis_label(family, op)
        fig, axes = plt.subplots(1, len(scens), figsize=(4.2 * len(scens), 3.6), squeeze=False)
        for ax, scen in zip(axes[0], scens):
            iae, crashed = summary[scen].get("iae", {}), summary[scen]["crashed"]
            points = ([(at_nominal, nominal)] if nominal and at_nominal is not None else []) + \
                [(p.magnitude, p) for p in perts]
            points = sorted(((m, p) for m, p in points if p.spec in iae), key=lambda mp: mp[0])
            for pol in cfg.policies:
                xs = [m for m, _ in points]
                ys = [iae[p.spec][pol][0] for _, p in points]
                line, = ax.plot(xs, ys, marker="o", ms=3, label=pol)
                for (m, p), y in zip(points, ys):
                    k = crashed[p.spec][pol][0]
                    if k > 0:
                        ax.plot(m, y if np.isfinite(y) else np.nan, "x", color=line.get_color(), ms=6 + k / 2, mew=2)
                        ax.annotate(f"{k:.0f}", (m, y), textcoords="offset points", xytext=(4, 4), fontsize=7,
                                    color=line.get_color())
            ax.set_title(scen)
            ax.set_xlabel(label)
            ax.set_ylabel("altitude IAE, IQM (m s)")
            ax.set_yscale("log")
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=7)
        fig.suptitle(f"Degradation under {family} (x: crashed episodes, count beside)", fontsize=10)
        fig.tight_layout()
        path = out / f"degradation_{family}.png"
        atomic_write(path, functools.partial(fig.savefig, dpi=100, format="png"))
        plt.close(fig)
        written.append(path)
    return written


def run(cfg: RobustnessConfig) -> dict:
    """Check every field (agents/training/validation.py: unknown or repeated names too), then run in a claimed folder
    (agents/training/run_folder.py: a fresh or --overwrite'd one, locked)."""
    check_config(cfg)
    _validate(cfg)  # before the --out folder is claimed
    with claimed_out(cfg, "robustness", "runs/robustness") as cfg:
        return _run(cfg)


def _run(cfg: RobustnessConfig) -> dict:
    """Run the benchmark and write every output; returns the summary."""
    start = time.perf_counter()
    out = Path(cfg.out)
    with scorecard_writer(out / "robustness.csv", out / "robustness.json") as write_rows:
        results, _, grid = run_grid(cfg, write_rows)
    summary = summarize(results, cfg, grid)
    table = markdown(summary, cfg)
    atomic_write_json(out / "config.json", asdict(cfg))
    atomic_write_text(out / "robustness.md", table + "\n")
    atomic_write_json(out / "summary.json", summary)
    if cfg.plots:
        degradation_plots(summary, cfg, grid, out)
    print(table)
    left_out = _grid_specs(cfg)[1]
    if left_out:
        print(f"robustness: the default grid less {_rows(len(left_out))} the {cfg.vehicle} vehicle does not fly "
              f"({', '.join(spec for spec, _ in left_out)}; why: robustness.md)")
    print(f"robustness: {len(cfg.policies)} policies x {len(cfg.scenarios)} scenarios x {len(grid)} perturbations x "
          f"{cfg.episodes} episodes in {time.perf_counter() - start:.1f} s; wrote {out}/")
    return summary
