"""``quadhover train``: SB3 PPO (or SAC) on the batched QuadHover env.

Pipeline: :class:`~agents.training.vec_adapter.QuadHoverSB3VecEnv` (all envs stepped by one kernel call per
scenario) -> ``VecMonitor`` (``monitor.csv``, with the termination reason of each episode) ->
``VecNormalize`` (observations, and rewards if ``norm_reward``) -> the algorithm.

Outputs in ``--out``, a folder of its own (never one holding another run: refused, replaced whole with
``--overwrite``, or a fresh default name), locked while the run writes; ``--resume`` continues a run in its
own folder with its history whole. Rules: docs/runs.md and :mod:`agents.training.run_folder`. Ctrl-C and SIGTERM
save a checkpoint and exit 130 / 143. Models, normalisers, ``config.json``, ``summary.json`` and ``evaluations.npz``
are written atomically (:mod:`agents.training.atomic`: a run stopped mid-save never leaves a corrupt file);
``monitor.csv`` and ``progress.csv`` are SB3's append-only logs (a resume's rewrite of ``progress.csv`` to its kept
rows is atomic too).

| file | what |
|------|------|
| ``config.json`` | the :class:`~agents.training.config.TrainConfig` of the run |
| ``env_options.json`` (also in ``checkpoints/``) | the :class:`quadhover_env.EnvOptions` of the training envs |
| ``model.zip``, ``vecnormalize.pkl`` | the final model and its observation normaliser |
| ``best_model.zip``, ``best_vecnormalize.pkl`` | the best evaluation (fewest crashes, then reward) |
| ``checkpoints/rl_model_<N>_steps.zip``, ``..._vecnormalize_<N>_steps.pkl`` | periodic, Ctrl-C |
| ``evaluations.npz`` | per evaluation: timesteps, episode rewards, lengths, crashes, scenario names |
| ``monitor.csv`` (``resume_<N>.monitor.csv`` after a resume) | one row per training episode |
| ``progress.csv`` | SB3's training log (and TensorBoard event files if tensorboard is installed) |
| ``summary.json`` | steps, wall time, env-steps/s, last evaluation |
| ``.quadhover.lock`` | the writer's lock (pid, host, start time, command) |
| ``.quadhover-run`` | the marker of a quadhover run folder (JSON naming the command; :mod:`~.run_folder`) |

``env_options.json`` is written and read by :mod:`agents.training.run_options`.

Loading a trained model (plain SB3 and the env; the default policy class, ``ThrustMeanPolicy``, is
in ``agents.training.thrust_mean``, so ``agents`` must be importable)::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize
    # the batched env (or a DummyVecEnv([lambda: gym.make("QuadHover-v0", frame_skip=2)]))
    from agents.training.vec_adapter import QuadHoverSB3VecEnv

    # the run's frame_skip (config.json; 2 by default): each action is held for that many 10 ms periods
    venv = VecNormalize.load("runs/NAME/vecnormalize.pkl", QuadHoverSB3VecEnv("gust", n_envs=1, frame_skip=2))
    venv.training = False       # freeze the statistics
    venv.norm_reward = False    # report raw rewards
    model = PPO.load("runs/NAME/model.zip", device="cpu")
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)

The policy sees *normalised* observations, so always feed it through the loaded ``VecNormalize``
(or ``venv.normalize_obs(raw_obs)`` on raw observations from a single env).
"""

from __future__ import annotations

import csv
import dataclasses
import importlib.util
import json
import math
import os
import signal
import sys
import time
import zipfile
from pathlib import Path
from typing import Any

from quadhover_env.scenarios import DT

from .atomic import atomic_write_json, atomic_write_text, remove_stale_temp_files
from .checkpoints import (is_complete, latest_checkpoint, run_models, save_checkpoint, save_model, save_vecnormalize,
                          vecnormalize_path_for)
from .config import (TrainConfig, flat_fields, flatten, legacy_train_config, option_docs, parse_scenarios,
                     replace_flat, to_json_dict, training_env_options)
from .errors import ConfigError, UserError
from .run_folder import claim, lock_existing
from .run_options import write_env_options
from .validation import check_config

# torch, SB3 and the modules built on them (vec_adapter, callbacks, thrust_mean, fast_start) are imported
# where a run starts: validating a config, reading a run folder and ``quadhover --help`` stay fast.

EXIT_INTERRUPTED = 130
"""Exit code after Ctrl-C (128 + SIGINT), once the checkpoint is saved."""


EXIT_TERMINATED = 143
"""Exit code after SIGTERM (128 + SIGTERM), once the checkpoint is saved."""

RESUMABLE = frozenset({
    "resume", "timesteps", "out", "eval_freq", "checkpoint_freq", "torch_threads", "device", "progress_bar",
    "verbose", "learning_rate", "lr_schedule", "n_epochs", "batch_size", "clip_range", "ent_coef", "max_grad_norm",
    "gradient_steps", "train_freq", "tau",
})
"""The TrainConfig fields a ``--resume`` may change: how long and how verbosely it trains, and the optimiser's
step sizes. Everything else (algorithm, network, envs, reward, seeds, evaluation set) is the run's own."""


def validate(cfg: TrainConfig, source: str = "") -> tuple:
    """Check every field of ``cfg`` (:data:`agents.training.validation.TRAIN_RULES`) and how they combine, before
    anything heavy is imported; returns the parsed scenarios. Raises ConfigError (a UserError and a ValueError)."""
    check_config(cfg, source)
    scenarios = parse_scenarios(cfg.scenario)
    where = f"{source}: " if source else ""
    if cfg.integral_zone > 0 and not cfg.error_integral:
        raise ConfigError(f"{where}--integral-zone {cfg.integral_zone:g} needs --error-integral (it limits where the "
                          "position-error integral accumulates)")
    try:  # how the env options combine (each alone is checked by its rule)
        training_env_options(cfg)
    except ValueError as e:
        raise ConfigError(f"{where}{e}") from None
    if cfg.n_envs < len(scenarios):
        raise ConfigError(f"{where}--n-envs {cfg.n_envs} is fewer than the {len(scenarios)} scenarios "
                          f"({', '.join(s.name for s in scenarios)}); use at least one env per scenario")
    if cfg.algo == "ppo" and cfg.ppo.n_steps * cfg.n_envs < 2:
        raise ConfigError(f"{where}--n-steps x --n-envs must be >= 2 for PPO, got {cfg.ppo.n_steps} x {cfg.n_envs}")
    if cfg.resume and cfg.overwrite:
        raise ConfigError("--overwrite cannot be combined with --resume (a resumed run continues its own folder)")
    if cfg.hover_start and cfg.algo != "ppo":
        raise ConfigError(f"{where}--hover-start is for PPO (its Gaussian policy's mean), not --algo {cfg.algo}")
    return scenarios


def run_dir_of(resume: str | Path) -> Path:
    """The run folder of a ``--resume`` path: the folder itself, or the one holding the checkpoint."""
    path = Path(resume)
    if path.is_dir():
        return path
    return path.parent.parent if path.parent.name == "checkpoints" else path.parent


def read_run_config(resume: str | Path) -> tuple[Path, TrainConfig]:
    """(run folder, its TrainConfig) of a ``--resume`` path; UserError if its config.json is missing or bad."""
    run_dir = run_dir_of(resume)
    config_file = run_dir / "config.json"
    if not Path(resume).exists():
        raise UserError(f"--resume {resume}: no such file")
    if not config_file.is_file():
        raise UserError(f"--resume {resume}: no config.json in {run_dir}, so this is not a run folder of "
                        "quadhover train (its settings are unknown); resume a run folder or one of its checkpoints")
    try:
        data = json.loads(config_file.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or data.get("config") != "TrainConfig":
            raise ValueError("not a TrainConfig (no \"config\": \"TrainConfig\")")
        base = legacy_train_config(data)
    except (OSError, ValueError, TypeError) as e:
        raise UserError(f"--resume: cannot read {config_file}: {' '.join(str(e).split())}") from None
    # --overwrite only decided how the run's folder was claimed; it is no setting of the run (a run started
    # with it records overwrite=true, and its resume, which never takes --overwrite, must still match)
    base = dataclasses.replace(base, overwrite=False)
    validate(dataclasses.replace(base, resume=""), source=str(config_file))
    return run_dir, base


def resume_config(resume: str | Path, **changes) -> TrainConfig:
    """The config to continue the run at ``resume`` with: its config.json, then ``changes``
    (only :data:`RESUMABLE` fields may differ; see :func:`check_resume_changes`)."""
    run_dir, base = read_run_config(resume)
    cfg = replace_flat(base, **{"resume": str(resume), "out": str(run_dir), "overwrite": False,
                                "timesteps": TrainConfig.timesteps, **changes})
    check_resume_changes(cfg, base, run_dir)
    return cfg


def check_resume_changes(cfg: TrainConfig, base: TrainConfig, run_dir: Path) -> None:
    """ConfigError naming the first option that differs from the resumed run's and may not change."""
    if cfg.out and Path(cfg.out).resolve() != run_dir.resolve():
        raise ConfigError(f"--out cannot be given with --resume: a resumed run continues in its own folder {run_dir}")
    new_values, old_values = flatten(cfg), flatten(base)
    for name in flat_fields(TrainConfig):
        new, old = new_values[name], old_values[name]
        if name not in RESUMABLE and new != old:
            shown = ",".join(map(str, old)) if isinstance(old, tuple) else old
            allowed = ", ".join("--" + n.replace("_", "-") for n in sorted(RESUMABLE - {"resume", "out"}))
            raise ConfigError(f"--{name.replace('_', '-')} cannot change on --resume (the run was trained with "
                              f"{shown!r}); only {allowed} may")


def resolve_resume(resume: str) -> tuple[Path, Path]:
    """(model zip, VecNormalize pickle) to resume from; UserError naming the file if missing or corrupt.

    A run folder resumes from its most trained *complete* model (model + its normaliser, ordered by step count,
    :func:`agents.training.checkpoints.latest_checkpoint`); a half-written one is skipped (said on stderr).
    """
    path = Path(resume)
    if path.is_dir():
        found = latest_checkpoint(path)
        if found is None:
            raise UserError(f"--resume {path}: no complete checkpoint (checkpoints/*_steps.zip or model.zip with "
                            "its normaliser) in this directory")
        newest = run_models(path)[0]
        if newest != found:
            print(f"quadhover train: the most trained checkpoint {newest} is incomplete "
                  f"(its normaliser is missing or was not saved with it); resuming from {found}", file=sys.stderr)
        path = found
    if not path.is_file():
        raise UserError(f"--resume {path}: no such file")
    if not zipfile.is_zipfile(path):
        raise UserError(f"--resume {path}: not an SB3 model zip (corrupt or wrong file)")
    vn_path = vecnormalize_path_for(path)
    if not vn_path.is_file():
        raise UserError(f"--resume {path}: its VecNormalize statistics {vn_path} are missing")
    if not is_complete(path):
        raise UserError(f"--resume {path}: its VecNormalize statistics {vn_path} were not saved with it "
                        "(a save was interrupted); resume the run folder to fall back to its newest complete "
                        "checkpoint")
    return path, vn_path


def default_out(cfg: TrainConfig) -> Path:
    return Path("runs") / f"{cfg.algo}_{cfg.scenario.replace(',', '+')}_s{cfg.seed}"


def learning_rate(cfg: TrainConfig) -> Any:
    """SB3's ``learning_rate``: the constant, or for ``--lr-schedule linear`` a schedule of SB3's
    ``progress_remaining`` (1 at the run's first step, 0 at its last) from ``cfg.learning_rate`` down to 0."""
    if cfg.lr_schedule == "linear":
        from stable_baselines3.common.utils import LinearSchedule

        return LinearSchedule(cfg.learning_rate, 0.0, 1.0)
    return cfg.learning_rate


def algo_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """Hyperparameters passed to the SB3 constructor (and to ``load`` on resume)."""
    common = dict(learning_rate=learning_rate(cfg), gamma=cfg.gamma)
    group = cfg.ppo if cfg.algo == "ppo" else cfg.sac
    return dict(common, batch_size=cfg.batch_size, **dataclasses.asdict(group))


HOVER_START_GAIN = 0.1
"""``--hover-start`` scales the action layer's initial weights by this (SB3 draws them orthogonal with gain
0.01 already): the initial policy is the hover command, barely moved by the observation."""


def hover_action(vehicle: str) -> float:
    """The action of the nominal ``vehicle``'s hover speed (the mean over several, comma-separated)."""
    from quadhover_env.spaces import omega_to_action

    from .config import parse_vehicles
    from .policies import nominal_params

    actions = []
    for name in parse_vehicles(vehicle):
        p = nominal_params(name)
        actions.append(float(omega_to_action(math.sqrt(p.m * p.g / (4.0 * p.b)), p.max_omega)))
    return sum(actions) / len(actions)


def start_at_hover(model, vehicle: str) -> None:
    """Set a new PPO model's action layer to output the nominal ``vehicle``'s hover action on every rotor (the
    mean of their hover actions for several vehicles)."""
    import torch

    hover = hover_action(vehicle)
    layer = model.policy.action_net
    with torch.no_grad():
        layer.bias.fill_(hover)
        layer.weight.mul_(HOVER_START_GAIN)


def policy_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    import torch.nn as nn

    act = {"tanh": nn.Tanh, "relu": nn.ReLU}[cfg.activation]
    net = list(cfg.net_arch)
    if cfg.algo == "ppo":
        return dict(net_arch=dict(pi=net, vf=net), activation_fn=act, log_std_init=cfg.log_std_init)
    return dict(net_arch=dict(pi=net, qf=net), activation_fn=act, log_std_init=cfg.log_std_init)


def train_episode_steps(seconds: float, frame_skip: int = 1) -> int:
    """``--train-episode-s`` in policy steps (``frame_skip`` control periods of 10 ms each), at least 1."""
    return max(int(round(seconds / (DT * frame_skip))), 1)


def adapter_keywords(cfg: TrainConfig, n_envs: int | None = None) -> dict[str, Any]:
    """The keywords of a run's adapter of ``n_envs`` envs (default ``cfg.n_envs``) besides its scenarios and env
    count: its :func:`~agents.training.config.training_env_options` (the time limit is set apart)."""
    return {k: v for k, v in training_env_options(cfg, n_envs).keywords().items() if k != "scenario"}


def make_envs(cfg: TrainConfig, out: Path, start_steps: int, vn_path: Path | None):
    """(training env, eval env, eval adapter): both VecNormalize(VecMonitor(adapter))."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from .vec_adapter import QuadHoverSB3VecEnv

    monitor_file = out / ("monitor.csv" if start_steps == 0 else f"resume_{start_steps}.monitor.csv")
    opts = adapter_keywords(cfg)
    train_opts = dict(opts, max_episode_steps=train_episode_steps(cfg.train_episode_s, cfg.frame_skip)) \
        if cfg.train_episode_s else opts
    train_monitor = VecMonitor(QuadHoverSB3VecEnv(cfg.scenario, cfg.n_envs, **train_opts), str(monitor_file),
                               info_keywords=("termination",))
    if vn_path is None:
        train_env = VecNormalize(train_monitor, norm_obs=True, norm_reward=cfg.norm_reward, gamma=cfg.gamma)
    else:
        try:
            train_env = VecNormalize.load(str(vn_path), train_monitor)
        except Exception as e:  # a corrupt pickle raises anything from UnpicklingError to EOFError
            raise UserError(f"--resume: cannot load VecNormalize statistics {vn_path}: "
                            f"{type(e).__name__}: {e}") from None
        train_env.training = True
    n_eval = cfg.n_eval_episodes * len(parse_scenarios(cfg.scenario))
    eval_adapter = QuadHoverSB3VecEnv(cfg.scenario, n_eval, **adapter_keywords(cfg, n_eval))
    eval_env = VecNormalize(VecMonitor(eval_adapter), training=False, norm_obs=True, norm_reward=False)
    return train_env, eval_env, eval_adapter


def _make_logger(out: Path, verbose: int, start_steps: int = 0):
    """SB3 logger writing ``progress.csv`` (and TensorBoard if installed); a resumed run appends to the
    CSV, keeping the rows up to its checkpoint's step (later ones belong to an abandoned continuation)."""
    from stable_baselines3.common.logger import Logger, make_output_format

    formats = [resumed_csv_format(str(out / "progress.csv"), start_steps)]
    if importlib.util.find_spec("tensorboard") is not None:
        formats.append(make_output_format("tensorboard", str(out)))
    if verbose >= 2:
        formats.append(make_output_format("stdout", str(out)))
    return Logger(str(out), formats)


STEP_COLUMN = "time/total_timesteps"


def resumed_csv_format(path: str, keep_up_to: int):
    """SB3's ``CSVOutputFormat`` on ``path``, already holding the old rows at steps <= ``keep_up_to``.

    The kept rows are written to a temporary file that replaces ``path`` (:func:`atomic_write_text`), so a kill
    during the rewrite leaves the old log whole; SB3 then appends to the new one."""
    from stable_baselines3.common.logger import CSVOutputFormat

    p = Path(path)
    if keep_up_to <= 0 or not p.is_file():
        return CSVOutputFormat(path)  # a new log (opens, truncates)
    old_lines = p.read_text(encoding="utf-8").splitlines(keepends=True)
    if not old_lines:
        return CSVOutputFormat(path)
    header = next(csv.reader([old_lines[0]]))
    col = header.index(STEP_COLUMN) if STEP_COLUMN in header else None
    kept = [old_lines[0]]
    for line in old_lines[1:]:
        row = next(csv.reader([line]), [])
        try:
            if col is not None and row[col] and float(row[col]) > keep_up_to:
                continue
        except (IndexError, ValueError):
            pass
        kept.append(line if line.endswith("\n") else line + "\n")
    atomic_write_text(p, "".join(kept))
    fmt = CSVOutputFormat(os.devnull)  # SB3's own opens its file with "w+" (truncating): continue the log instead
    fmt.file.close()
    fmt.file = open(p, "r+", encoding="utf-8")  # read and write (SB3 rewrites the header when columns are added)
    fmt.file.seek(0, os.SEEK_END)
    fmt.keys = header
    return fmt


def _progress_bar_available() -> bool:
    return all(importlib.util.find_spec(m) is not None for m in ("tqdm", "rich"))


def _show_progress_bar(cfg: TrainConfig) -> bool:
    """SB3's bar only where someone watches it: asked for, verbose, and stdout a terminal."""
    return cfg.progress_bar and cfg.verbose >= 1 and sys.stdout.isatty() and _progress_bar_available()


def run_train(cfg: TrainConfig) -> int:
    """Train as ``cfg`` says; returns the exit code (0 done, 130 Ctrl-C, 143 SIGTERM). Raises UserError.

    A new run claims its folder (:func:`agents.training.run_folder.claim`); a resumed one (``cfg.resume``, best
    built with :func:`resume_config`) continues in its own folder. Either holds the folder's lock to the end.
    """
    validate(cfg)
    if cfg.resume:
        run_dir, base = read_run_config(cfg.resume)
        check_resume_changes(cfg, base, run_dir)
        lock = lock_existing(run_dir, f"train --resume {cfg.resume}")
        out = run_dir
    else:
        out, lock = claim(cfg.out, default_out(cfg), "train", cfg.overwrite)
    try:
        for folder in (out, out / "checkpoints"):
            remove_stale_temp_files(folder)
        resume = resolve_resume(cfg.resume) if cfg.resume else None
        return _train(dataclasses.replace(cfg, out=str(out)), out, resume)
    finally:
        lock.release()


def _train(cfg: TrainConfig, out: Path, resume: tuple[Path, Path] | None) -> int:
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList

    from .callbacks import AtomicCheckpointCallback, HoverEvalCallback, StopOnSignal, drop_abandoned_history
    from .fast_start import skip_distribution_checks, skip_dynamo_disable_wrappers, without_torch_compiler
    from .thrust_mean import ThrustMeanPolicy

    torch.set_num_threads(cfg.torch_threads)
    skip_dynamo_disable_wrappers()  # agents/training/fast_start.py: ~1 s less start-up
    skip_distribution_checks()  # the same weights, less CPU
    algos: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
    algo_cls = algos[cfg.algo]
    out.mkdir(parents=True, exist_ok=True)

    if resume is None:
        train_env, eval_env, eval_adapter = make_envs(cfg, out, 0, None)
        policy = ThrustMeanPolicy if cfg.algo == "ppo" else "MlpPolicy"  # PPO: the thrust-mean deterministic action
        model = algo_cls(policy, train_env, seed=cfg.seed, device=cfg.device, verbose=0,
                         policy_kwargs=policy_kwargs(cfg), **algo_kwargs(cfg))
        if cfg.hover_start:
            start_at_hover(model, cfg.vehicle)
    else:
        model_path, vn_path = resume
        try:
            with zipfile.ZipFile(model_path) as z:
                z.testzip()
            data_steps = algo_cls.load(model_path, device=cfg.device).num_timesteps
        except Exception as e:
            raise UserError(f"--resume: cannot load {cfg.algo.upper()} model {model_path}: "
                            f"{type(e).__name__}: {e}") from None
        train_env, eval_env, eval_adapter = make_envs(cfg, out, data_steps, vn_path)
        model = algo_cls.load(model_path, env=train_env, device=cfg.device, **algo_kwargs(cfg))
        model.set_random_seed(cfg.seed + model.num_timesteps)  # a new, reproducible stream for the new envs
    without_torch_compiler(model)
    start_steps = model.num_timesteps
    if resume is not None:  # evaluations and a best model past the checkpoint belong to an abandoned continuation
        drop_abandoned_history(out, start_steps)
    eval_cb = HoverEvalCallback(eval_env, eval_adapter, cfg.eval_seed, cfg.eval_freq, cfg.n_envs, str(out),
                                verbose=cfg.verbose, start_timesteps=start_steps) if cfg.eval_freq > 0 else None
    model.set_logger(_make_logger(out, cfg.verbose, start_steps))
    atomic_write_json(out / "config.json", dict(to_json_dict(cfg), resumed_from=str(resume[0]) if resume else None,
                                                start_timesteps=start_steps, help=option_docs(TrainConfig)))
    options = training_env_options(cfg)
    for folder in (out, out / "checkpoints"):  # beside every model and checkpoint the run writes
        folder.mkdir(exist_ok=True)
        write_env_options(folder, options)
    callbacks: list[BaseCallback] = [AtomicCheckpointCallback(cfg.checkpoint_freq, str(out / "checkpoints"),
                                                              cfg.n_envs)] if cfg.checkpoint_freq > 0 else []
    if eval_cb is not None:
        callbacks.append(eval_cb)

    interrupted = False
    t0 = time.perf_counter()
    with StopOnSignal() as stop:
        try:
            model.learn(cfg.timesteps, callback=CallbackList([stop, *callbacks]), reset_num_timesteps=False,
                        progress_bar=_show_progress_bar(cfg))
        except KeyboardInterrupt:  # the second Ctrl-C
            interrupted = True
        interrupted = interrupted or stop.requested
    wall = time.perf_counter() - t0
    eval_time = eval_cb.eval_time if eval_cb is not None else 0.0  # evaluations during learn
    trained = model.num_timesteps - start_steps

    if interrupted:
        code = EXIT_TERMINATED if stop.signum == signal.SIGTERM else EXIT_INTERRUPTED
        try:
            saved, saved_vn = save_checkpoint(model, out / "checkpoints")
        except KeyboardInterrupt:
            print("interrupted again while saving: no checkpoint written", file=sys.stderr)
            return code
        print(f"interrupted at {model.num_timesteps:,} steps: checkpoint saved to {saved} "
              f"(normaliser {saved_vn}); continue with: quadhover train --resume {saved}", file=sys.stderr)
        return code

    evaluated = eval_cb is not None and eval_cb.evaluations_timesteps[-1:] == [model.num_timesteps]
    if eval_cb is not None and not evaluated:
        eval_cb.evaluate_now()  # so that best_model also considers the final weights
    save_model(model, out / "model.zip")
    save_vecnormalize(model.get_vec_normalize_env(), out / "vecnormalize.pkl")
    train_time = max(wall - eval_time, 1e-9)
    summary = dict(algo=cfg.algo, scenario=cfg.scenario, start_timesteps=start_steps, num_timesteps=model.num_timesteps,
                   wall_time_s=round(wall, 2), eval_time_s=round(eval_time, 2),
                   env_steps_per_s=round(trained / train_time, 1), torch_threads=cfg.torch_threads,
                   last_eval=eval_cb.last_result if eval_cb is not None else None)
    atomic_write_json(out / "summary.json", summary)
    if cfg.verbose >= 1:
        print(f"trained {trained:,} steps in {wall:.1f} s ({trained / train_time:,.0f} env-steps/s without the "
              f"{eval_time:.1f} s of evaluation); "
              f"model {out / 'model.zip'}, normaliser {out / 'vecnormalize.pkl'}"
              + (f", best {out / 'best_model.zip'}" if eval_cb is not None else ""), file=sys.stderr)
    train_env.close()
    eval_env.close()
    return 0
