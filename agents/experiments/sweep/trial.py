"""One sweep trial: a ``quadhover train`` run, then the standard evaluation of its final model.

A trial works in ``trials/.<id>.partial/`` and renames it to ``trials/<id>/`` when everything is
written, so ``trials/<id>/result.json`` exists only for a finished trial: that folder is the done
marker ``--resume`` trusts. A trial that raises writes ``errors/<id>.json`` (type, message,
traceback) and re-raises, so Ray Tune records it as errored; its partial folder is kept to be
looked at and is replaced when the trial is run again.

| file in ``trials/<id>/`` | what |
|------|------|
| ``trial.json`` | the trial's id, grid values and full TrainConfig |
| ``train/`` | the ``quadhover train`` run (model.zip, vecnormalize.pkl, config.json, summary.json, ...) |
| ``scorecard.csv``, ``scorecard.json`` | one row per evaluation episode and scenario (agents.training.evaluate) |
| ``result.json`` | objective values, wall times, the Ray node (id, IP) and process that ran it |
| ``beat.json`` | with a ``beat`` section: every scored checkpoint (steps, wall time, score) and the reference's score |

With a ``beat`` section the training is watched by :func:`agents.experiments.time_to_beat.watch_training`: its
checkpoints are scored on the gust as they appear (the trainer suspended meanwhile), the trainer is
stopped at the first that beats the reference, and that checkpoint is the model the standard
evaluation scores (the final model if none beats). ``result.json`` then also holds ``beat``
(bool), ``steps_to_beat`` and ``time_to_beat_s`` (censored at twice the budget / the training time
when it does not beat: see :data:`~agents.experiments.sweep.spec.BEAT_OBJECTIVES`).
"""

from __future__ import annotations

import ctypes
import dataclasses
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from quadhover_env.scoring import METRICS

from agents.training.atomic import atomic_write_json, atomic_write_text
from agents.training.config import flatten, to_json_dict
from agents.training.evaluate import rows_to_csv, scorecard_rows, seeds_for, streamed_scores
from agents.training.policies import make_policy
from agents.training.stats import iqm, mean

from .spec import CRASH_FRACTION, Evaluation, parse_beat, parse_evaluation, train_config


def trial_dir(sweep_dir: Path, trial_id: str) -> Path:
    return Path(sweep_dir) / "trials" / trial_id


def partial_dir(sweep_dir: Path, trial_id: str) -> Path:
    return Path(sweep_dir) / "trials" / f".{trial_id}.partial"


def error_file(sweep_dir: Path, trial_id: str) -> Path:
    return Path(sweep_dir) / "errors" / f"{trial_id}.json"


def is_done(sweep_dir: Path, trial_id: str) -> bool:
    return (trial_dir(sweep_dir, trial_id) / "result.json").is_file()


def node_info() -> dict[str, Any]:
    """Where this code runs: the Ray node id and IP if inside Ray, the host and process id."""
    info: dict[str, Any] = {"hostname": socket.gethostname(), "pid": os.getpid()}
    try:
        import ray  # the sweep extra's, loaded if a trial runs inside Ray

        if ray.is_initialized():
            ctx = ray.get_runtime_context()
            info["node_id"] = ctx.get_node_id()
            info["node_ip"] = ray.util.get_node_ip_address()
    except ImportError:
        pass
    return info


def evaluate_model(model_zip: Path, evaluation: Evaluation, labels: dict[str, Any]) -> list[dict]:
    """The scorecard rows of the model on the evaluation's seeded episodes of every scenario."""
    return score_policy(make_policy(str(model_zip)), evaluation, labels)


EVAL_CHUNK = 100
"""Evaluation episodes flown at once: the trajectories in memory are bounded by this, not by the episode count."""


def score_policy(policy, evaluation: Evaluation, labels: dict[str, Any], chunk: int = EVAL_CHUNK) -> list[dict]:
    """Scorecard rows (agents.training.evaluate) of ``policy`` on every evaluation scenario, labelled; the episodes
    are flown ``chunk`` at a time and only their scores kept (docs/runs.md: what the batch can change)."""
    seeds = seeds_for(evaluation.episodes, evaluation.seed)
    rows: list[dict] = []
    for scen in evaluation.scenarios:
        _, scores = streamed_scores(policy, scen, seeds, chunk, vehicle=evaluation.vehicle)
        rows += scorecard_rows(scores, seeds, **labels, scenario=scen)
    return rows


def objectives(rows: list[dict], metrics: tuple[str, ...]) -> dict[str, float]:
    """IQM over the evaluation episodes of each metric (``crashed``: its mean), and the crash fraction.

    A crashed episode counts as +inf in every lower-is-better metric other than ``crashed`` (a crash
    must never look good, e.g. a short IAE); an infinite IQM is reported as 1e9, which Optuna can rank.
    """
    crashed = np.array([r["crashed"] for r in rows], dtype=float)
    out = {CRASH_FRACTION: float(crashed.mean())}
    for m in METRICS:
        if m.lower_is_better is None or (m.key not in metrics and m.key not in ("iae", "gust_peak_deviation")):
            continue
        x = np.array([r[m.key] for r in rows], dtype=float)
        if m.key != "crashed":
            x = np.where(crashed > 0, np.inf if m.lower_is_better else -np.inf, x)
        x = x[~np.isnan(x)]
        with np.errstate(invalid="ignore"):
            if not x.size:
                value = float("nan")
            else:
                value = mean(x) if m.key == "crashed" else iqm(x)
        out[m.key] = float(np.clip(value, -1e9, 1e9)) if not np.isnan(value) else value
    return out


def train_argv(cfg) -> list[str]:
    """``quadhover train`` options reproducing ``cfg`` (a TrainConfig) exactly."""
    argv = []
    for name, value in flatten(cfg).items():  # a group's options by their plain names, as the CLI takes them
        flag = "--" + name.replace("_", "-")
        if isinstance(value, bool):
            argv.append(flag if value else "--no-" + name.replace("_", "-"))
        elif isinstance(value, tuple):
            argv += [flag, ",".join(map(str, value))]
        elif name == "resume" and not value:
            continue
        else:
            argv += [flag, repr(value) if isinstance(value, float) else str(value)]
    return argv


def _die_with_parent() -> None:
    """In the child: get SIGTERM when the trial's process ends (Linux), so a trial stopped by Ray Tune
    (Ctrl-C of the sweep, a lost node) never leaves an orphan training run behind."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _train_command(cfg) -> tuple[list[str], dict[str, str]]:
    return ([sys.executable, "-m", "agents.cli", "train", *train_argv(cfg)],
            dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1"))


def train_cli(cfg, log: Path, timeout: float | None = None) -> None:
    """Run ``quadhover train`` in a child process (its own main thread, so Ctrl-C handling and numba work
    as on the command line); RuntimeError with the last lines of its log if it fails, TimeoutError (the child
    killed) if it runs longer than ``timeout`` seconds."""
    cmd, env = _train_command(cfg)
    with open(log, "w") as f:
        proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=env, preexec_fn=_die_with_parent)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            raise TimeoutError(f"stopped after the time limit of {timeout:g} s (--trial-timeout)") from None
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    if code != 0:
        tail = " | ".join(log.read_text().strip().splitlines()[-3:])
        raise RuntimeError(f"quadhover train exited with code {code}: {tail}")


def run_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """Train and evaluate one trial (``trial``: ``sweep_dir``, ``trial_id``, ``train``, ``varying``,
    ``evaluation``, optionally ``timeout``: seconds the training may take); returns its result. Exceptions
    are recorded in ``errors/<id>.json`` and re-raised."""
    sweep_dir = Path(trial["sweep_dir"])
    trial_id = trial["trial_id"]
    work = partial_dir(sweep_dir, trial_id)
    try:
        return _run(trial, sweep_dir, trial_id, work)
    except BaseException as e:
        atomic_write_json(error_file(sweep_dir, trial_id), dict(
            trial_id=trial_id, varying=trial["varying"], error=f"{type(e).__name__}: {e}",
            traceback=traceback.format_exc(), node=node_info()))
        raise


def _run(trial: dict[str, Any], sweep_dir: Path, trial_id: str, work: Path) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    if work.exists():
        shutil.rmtree(work)  # an earlier, unfinished attempt of this same trial
    work.mkdir(parents=True)
    error_file(sweep_dir, trial_id).unlink(missing_ok=True)
    evaluation = parse_evaluation(trial["evaluation"])
    beat = parse_beat(trial["beat"]) if trial.get("beat") is not None else None
    cfg = train_config(trial["train"], out=str(work / "train"), beat=beat)
    atomic_write_json(work / "trial.json", dict(trial_id=trial_id, varying=trial["varying"],
                                                train=to_json_dict(cfg), evaluation=trial["evaluation"],
                                                beat=trial.get("beat")))
    extra: dict[str, Any] = {}
    model = work / "train" / "model.zip"
    timeout = float(trial.get("timeout") or 0) or None  # --trial-timeout: the training's wall-clock limit
    if beat is None:
        train_cli(cfg, work / "train.log", timeout)
    else:
        model, extra = train_to_beat(cfg, beat, work, timeout, vehicle=evaluation.vehicle)
    train_wall = time.perf_counter() - t0
    if beat is not None and not extra["beat"]:
        extra.update(steps_to_beat=2 * cfg.timesteps, time_to_beat_s=round(2 * train_wall, 2))
    rows = evaluate_model(model, evaluation, {"trial_id": trial_id})
    atomic_write_text(work / "scorecard.csv", rows_to_csv(rows))
    atomic_write_json(work / "scorecard.json", rows)
    result = dict(trial_id=trial_id, varying=trial["varying"], **objectives(rows, evaluation.metrics), **extra,
                  train_wall_time_s=round(train_wall, 2), wall_time_s=round(time.perf_counter() - t0, 2),
                  node=node_info())
    atomic_write_json(work / "result.json", result)
    final = trial_dir(sweep_dir, trial_id)
    if final.exists():  # a concurrent duplicate finished first (e.g. a restored Tune trial): keep that one
        shutil.rmtree(work)
    else:
        os.replace(work, final)
    return result


def train_to_beat(cfg, beat, work: Path, timeout: float | None = None,
                  vehicle: str = "ideal") -> tuple[Path, dict[str, Any]]:
    """Train ``cfg`` watched by :func:`agents.experiments.time_to_beat.watch_training`; (model to evaluate, beat
    fields). The checkpoints and the reference fly the gust episodes of ``vehicle`` (the evaluation's).

    The fields are ``beat`` and, if it beat, ``steps_to_beat`` and ``time_to_beat_s``; ``beat.json``
    records every scored checkpoint. RuntimeError if the trainer failed (not killed at a beat).
    """
    from ..time_to_beat import reference_score, watch_training  # only for a spec with a beat section

    ref = reference_score(beat.reference, vehicle)
    cmd, env = _train_command(cfg)
    run = watch_training(cmd, work / "train" / "checkpoints", ref, seed=cfg.seed, env=env, log=lambda *_: None,
                         stderr_path=work / "train.log", preexec_fn=_die_with_parent, timeout=timeout,
                         vehicle=vehicle)
    first = run.first_beat
    if run.returncode != 0 and not (first is not None and run.returncode == -signal.SIGKILL):
        tail = " | ".join(run.stderr.strip().splitlines()[-3:])
        raise RuntimeError(f"quadhover train exited with code {run.returncode}: {tail}")
    atomic_write_json(work / "beat.json", dict(reference=beat.reference, reference_score=ref,
                                               checkpoint_every=beat.checkpoint_every,
                                               checkpoints=[dataclasses.asdict(c) for c in run.checkpoints]))
    fields: dict[str, Any] = dict(beat_reference=beat.reference, beat=first is not None)
    if first is None:
        return work / "train" / "model.zip", fields
    return Path(first.path), dict(fields, steps_to_beat=first.steps, periods_to_beat=first.periods,
                                  time_to_beat_s=round(first.wall, 2))
