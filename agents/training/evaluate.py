"""``quadhover evaluate``: one harness for every policy, on seeded episodes of the batched env.

Episode i of a run with ``--seed S0`` is seeded ``S0 + i`` for every policy, so all of them meet the
same initial states and the same gust and turbulence realisations.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadhover_env.rollout import rollout
from quadhover_env.scenarios import get_scenario
from quadhover_env.scoring import METRICS, Trajectory, score

from .atomic import atomic_open, atomic_write, atomic_write_json
from .config import parse_vehicle
from .errors import UserError
from .policies import make_policy, nominal_params
from .run_folder import claimed_out
from .validation import check_config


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
    """Vehicle flown: ideal, realistic or crazyflie (quadhover_env.VEHICLES); the PID, LQR and fuzzy controllers
    are built from its parameters, a trained policy is not told."""
    out: str = ""
    """Output directory: scorecard.csv, scorecard.json, trajectories.npz, config.json. Default runs/evaluate,
    or a fresh runs/evaluate-2, -3, ... if that one holds results (printed); a given one that holds results
    is refused unless --overwrite."""
    overwrite: bool = False
    """Replace the results in --out (all its files are removed first) instead of refusing."""
    save_trajectories: int = 20
    """Episodes (the first N) whose whole trajectories go to trajectories.npz (0: none); the scorecards
    cover every episode."""
    chunk: int = 100
    """Episodes flown at once (one vector env each batch): memory grows with this (about 0.5 MB per
    episode of 30 s), not with --episodes; results do not depend on it."""


DEFAULT_OUT = "runs/evaluate"


def seeds_for(episodes: int, seed: int) -> list[int]:
    """The episode seeds every policy is scored on."""
    if episodes < 1:
        raise UserError(f"--episodes must be >= 1, got {episodes}")
    if seed < 0:
        raise UserError(f"--seed must be >= 0, got {seed}")
    return list(range(seed, seed + episodes))


def evaluate_policy(policy, scenario, seeds: list[int], **env_kwargs) -> tuple[Trajectory, dict[str, np.ndarray]]:
    """Roll ``policy`` out on ``seeds`` and score it.

    ``env_kwargs`` (``vehicle``, ``randomize``) choose the experiment's vehicle; a trained policy
    is flown with its own ``"policy"`` options (:func:`quadhover_env.rollout.rollout`).
    """
    try:
        scen = get_scenario(scenario)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    kwargs = env_kwargs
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


def slice_trajectory(traj: Trajectory, n: int) -> Trajectory:
    """The first ``n`` episodes of ``traj``."""
    per_episode = {f: getattr(traj, f)[:n] for f in ("states", "rotor_speeds", "wind", "length", "termination",
                                                     "target")}
    if traj.actions is not None:
        per_episode["actions"] = traj.actions[:n]
    if isinstance(traj.hover_omega, np.ndarray):  # one per episode (one for all is a float)
        per_episode["hover_omega"] = traj.hover_omega[:n]
    return dataclasses.replace(traj, **per_episode)


def batches(seeds: list[int], chunk: int, first: int = 0) -> list[list[int]]:
    """``seeds`` in consecutive batches of ``chunk`` (the first one ``max(chunk, first)`` long)."""
    head = max(chunk, first)
    return [seeds[:head]] + [seeds[i:i + chunk] for i in range(head, len(seeds), chunk)] if seeds else []


def stream_scores(policy, scenario, seeds: list[int], chunk: int, keep_trajectories: int = 0,
                  **env_kwargs) -> Iterator[tuple[list[int], Trajectory, dict[str, np.ndarray]]]:
    """(seeds, trajectory, scores) of each batch of :func:`batches`: at most ``max(chunk,
    keep_trajectories)`` episodes are in memory at once, whatever ``len(seeds)``."""
    for batch in batches(seeds, chunk, keep_trajectories):
        traj, scores = evaluate_policy(policy, scenario, batch, **env_kwargs)
        yield batch, traj, scores
        del traj, scores  # before the next batch is flown: one batch in memory, not two


def concat_scores(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The scores of consecutive batches as one dict of per-episode arrays."""
    return {k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in parts[0]}


def streamed_scores(policy, scenario, seeds: list[int], chunk: int, keep_trajectories: int = 0,
                    **env_kwargs) -> tuple[Trajectory | None, dict[str, np.ndarray]]:
    """(the first ``keep_trajectories`` episodes' trajectory, or None; every episode's scores), flown in
    batches by :func:`stream_scores` (one batch: the numbers of one :func:`evaluate_policy` call on ``seeds``;
    several: see docs/runs.md), with at most ``max(chunk, keep_trajectories)`` episodes' trajectories in memory."""
    parts: list[dict[str, np.ndarray]] = []
    kept: Trajectory | None = None
    for _, traj, scores in stream_scores(policy, scenario, seeds, chunk, keep_trajectories, **env_kwargs):
        parts.append({k: np.asarray(v) for k, v in scores.items()})
        if kept is None and keep_trajectories:
            kept = slice_trajectory(traj, keep_trajectories)
        del traj, scores
    return kept, concat_scores(parts)


@contextlib.contextmanager
def scorecard_writer(csv_path: Path, json_path: Path) -> Iterator[Callable[[list[dict]], None]]:
    """A function writing rows to ``csv_path`` and ``json_path`` as they come; the files get exactly the bytes
    of :func:`rows_to_csv` and :func:`~agents.training.atomic.atomic_write_json` of all the rows, and appear
    (atomically) when the block ends without an exception."""
    with atomic_open(csv_path, "w", newline="", encoding="utf-8") as csv_file, \
            atomic_open(json_path, "w", encoding="utf-8") as json_file:
        state: dict[str, Any] = {"writer": None}

        def write(rows: list[dict]) -> None:
            for row in rows:
                if state["writer"] is None:
                    writer = csv.DictWriter(csv_file, fieldnames=list(row))
                    writer.writeheader()
                    state["writer"] = writer
                    json_file.write("[\n")
                else:
                    json_file.write(",\n")
                state["writer"].writerow(row)
                json_file.write("\n".join("  " + line for line in json.dumps(row, indent=2).splitlines()))

        yield write
        json_file.write("[]\n" if state["writer"] is None else "\n]\n")


def run(cfg: EvaluateConfig) -> dict[str, np.ndarray]:
    """Evaluate into a claimed folder (:mod:`agents.training.run_folder`) and write the outputs; returns the scores.

    Per-episode results are written batch by batch (:func:`stream_scores`) to temporary files that
    become ``scorecard.csv`` / ``scorecard.json`` at the end, so memory does not grow with ``episodes``
    beyond the scores themselves (~200 bytes an episode).
    """
    check_config(cfg)
    with claimed_out(cfg, "evaluate", DEFAULT_OUT) as cfg:
        return _run(cfg)


def _run(cfg: EvaluateConfig) -> dict[str, np.ndarray]:
    seeds = seeds_for(cfg.episodes, cfg.seed)
    vehicle = parse_vehicle(cfg.vehicle)
    policy = make_policy(cfg.policy, nominal_params(vehicle))
    out = Path(cfg.out)
    atomic_write_json(out / "config.json", asdict(cfg))
    parts: list[dict[str, np.ndarray]] = []
    kept: Trajectory | None = None
    with atomic_open(out / "scorecard.csv", "w", newline="", encoding="utf-8") as csv_file, \
            atomic_open(out / "scorecard.json", "w", encoding="utf-8") as json_file:
        writer = None
        json_file.write("[")
        for batch, traj, scores in stream_scores(policy, cfg.scenario, seeds, cfg.chunk, cfg.save_trajectories,
                                                 vehicle=vehicle):
            rows = scorecard_rows(scores, batch, policy=cfg.policy, scenario=cfg.scenario)
            if writer is None:
                writer = csv.DictWriter(csv_file, fieldnames=list(rows[0]))
                writer.writeheader()
            writer.writerows(rows)
            for row in rows:
                json_file.write(("\n  " if not parts and row is rows[0] else ",\n  ") + json.dumps(row))
            parts.append({k: np.asarray(v) for k, v in scores.items()})
            if kept is None and cfg.save_trajectories:
                kept = slice_trajectory(traj, cfg.save_trajectories)
            del traj
        json_file.write("\n]\n")
    if kept is not None:
        save_trajectory(out / "trajectories.npz", kept)
    scores = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    crashed = int(scores["crashed"].sum())
    print(f"{cfg.policy} on {cfg.scenario} ({cfg.vehicle} vehicle): {len(seeds)} episodes, {crashed} crashed; "
          f"IAE median {np.nanmedian(scores['iae']):.3f} m.s; wrote {out}/")
    return scores
