"""``quadhover evaluate``: one harness for every policy, on seeded episodes of the batched env.

Episode i of a run with ``--seed S0`` is seeded ``S0 + i`` for every policy, so all of them meet the
same initial states and the same gust and turbulence realisations.
"""

from __future__ import annotations

import csv
import io
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from quadhover_env.rollout import rollout
from quadhover_env.scenarios import get_scenario
from quadhover_env.scoring import METRICS, Trajectory, score

from .atomic import atomic_write, atomic_write_json, atomic_write_text
from .config import parse_vehicle
from .errors import UserError
from .policies import make_policy


@dataclass
class EvaluateConfig:
    """Score one policy on seeded episodes of one scenario."""

    policy: str = "fuzzy"
    """fuzzy | fuzzy-tuned | pid | lqr | pretrained | path to a model .zip (vecnormalize.pkl beside it)."""
    scenario: str = "gust"
    """hover | gust | cosine_gust | turbulence | tilted."""
    episodes: int = 20
    """Number of episodes; episode i is seeded seed + i."""
    seed: int = 0
    """Seed of the first episode."""
    vehicle: str = "ideal"
    """Vehicle flown: ideal or realistic (quadhover_env.VEHICLES); the policy is not told."""
    out: str = "runs/evaluate"
    """Output directory: scorecard.csv, scorecard.json, trajectories.npz, config.json."""


def seeds_for(episodes: int, seed: int) -> list[int]:
    """The episode seeds every policy is scored on."""
    if episodes < 1:
        raise UserError(f"--episodes must be >= 1, got {episodes}")
    if seed < 0:
        raise UserError(f"--seed must be >= 0, got {seed}")
    return list(range(seed, seed + episodes))


def evaluate_policy(policy, scenario, seeds: list[int], **env_kwargs) -> tuple[Trajectory, dict[str, np.ndarray]]:
    """Roll ``policy`` out on ``seeds`` and score it.

    ``env_kwargs`` (``vehicle``, ``randomize``) choose the experiment's vehicle; the policy's own
    ``env_kwargs`` attribute (e.g. ``action_history`` for a model trained with it) is added.
    """
    try:
        scen = get_scenario(scenario)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    kwargs = {**getattr(policy, "env_kwargs", {}), **env_kwargs}
    traj = rollout(policy, scen, seeds, **kwargs)
    return traj, score(traj)


def scorecard_rows(scores: dict[str, np.ndarray], seeds: list[int], **labels) -> list[dict]:
    """One dict per episode: labels, seed, every metric and the termination reason."""
    rows = []
    for i, seed in enumerate(seeds):
        row = dict(labels)
        row["seed"] = seed
        for m in METRICS:
            row[m.key] = float(scores[m.key][i])
        row["termination"] = str(scores["termination"][i])
        rows.append(row)
    return rows


def rows_to_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def save_trajectory(path: Path, traj: Trajectory) -> None:
    """Write a Trajectory as .npz, atomically."""

    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            np.savez_compressed(
                f, dt=traj.dt, states=traj.states, rotor_speeds=traj.rotor_speeds, wind=traj.wind,
                length=traj.length, termination=np.asarray(traj.termination, dtype=str), target=traj.target,
                hover_omega=np.asarray(traj.hover_omega),
                gust_window=np.asarray(traj.gust_window if traj.gust_window else (np.nan, np.nan)),
            )

    atomic_write(path, write)


def run(cfg: EvaluateConfig) -> dict[str, np.ndarray]:
    """Evaluate and write the outputs; returns the scores."""
    seeds = seeds_for(cfg.episodes, cfg.seed)
    try:
        vehicle = parse_vehicle(cfg.vehicle)
    except ValueError as e:
        raise UserError(str(e)) from None
    policy = make_policy(cfg.policy)
    traj, scores = evaluate_policy(policy, cfg.scenario, seeds, vehicle=vehicle)
    out = Path(cfg.out)
    rows = scorecard_rows(scores, seeds, policy=cfg.policy, scenario=cfg.scenario)
    atomic_write_json(out / "config.json", asdict(cfg))
    atomic_write_text(out / "scorecard.csv", rows_to_csv(rows))
    atomic_write_json(out / "scorecard.json", rows)
    save_trajectory(out / "trajectories.npz", traj)
    crashed = int(scores["crashed"].sum())
    print(f"{cfg.policy} on {cfg.scenario} ({cfg.vehicle} vehicle): {len(seeds)} episodes, {crashed} crashed; "
          f"IAE median {np.nanmedian(scores['iae']):.3f} m.s; wrote {out}/")
    return scores
