"""rl-baselines3-zoo with QuadHover-v0 registered, and QuadHover's scorecard for the agents it trains.

    python -m agents.experiments.zoo train --algo sac --env QuadHover-v0 -conf agents/hyperparams/sac.yml
    python -m agents.experiments.zoo enjoy --algo sac --env QuadHover-v0 -f logs/
    python -m agents.experiments.zoo record_video --algo sac --env QuadHover-v0 -f logs/ -n 1000
    python -m agents.experiments.zoo score --algo sac -f logs/ --scenario hover --episodes 10

The first word names an rl-zoo3 script (:data:`ZOO_SCRIPTS`); the rest are that script's own
arguments, passed through unchanged. The module imports :mod:`quadhover_env` (which registers
``QuadHover-v0``) and then runs the script as ``python -m rl_zoo3.<script>`` would. That is what
``rl_zoo3.record_video`` needs: unlike ``train`` and ``enjoy`` it has no ``--gym-packages`` option,
so run directly it fails with ``NameNotFound: Environment QuadHover doesn't exist``.

``score`` flies a trained rl-zoo agent (any of its algorithms, with the ``VecNormalize`` statistics
rl-zoo saved beside it) on seeded episodes through :func:`quadhover_env.rollout.rollout` and prints
the mean of the benchmark's metrics (:mod:`quadhover_env.scoring`), the same numbers
``quadhover evaluate`` reports for its own models. ``--untrained`` scores a freshly initialised
agent with the run's hyperparameters instead (the baseline a trained agent must beat).
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import json
import pickle
import runpy
import sys
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numba

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from quadhover_env import EnvOptions
from quadhover_env.scoring import summarize

from agents.training.atomic import atomic_write_text
from agents.training.errors import UserError
from agents.training.evaluate import evaluate_policy, seeds_for
from agents.training.policies import NormalizedSB3Policy

# rl_zoo3, torch, SB3 and yaml are imported where a script runs (rl_zoo3 is optional)

ZOO_SCRIPTS = {
    "train": "rl_zoo3.train",
    "enjoy": "rl_zoo3.enjoy",
    "record_video": "rl_zoo3.record_video",
    "record_training": "rl_zoo3.record_training",
}
"""Script name -> the rl_zoo3 module run as ``__main__`` with the remaining arguments."""

SCORE_METRICS = ("crashed", "iae", "settling_time", "steady_state_error", "attitude_rms", "horizontal_drift")
"""Metrics ``score`` prints (means over episodes; every metric is in the JSON it writes with ``--out``)."""

EXIT_USAGE = 2


def run_zoo_script(script: str, args: Sequence[str]) -> None:
    """Run rl-zoo3's ``script`` with command-line ``args``, QuadHover-v0 registered first.

    Raises UserError for an unknown script or if rl-zoo3 is not installed. A script that exits
    (argparse errors, ``--help``) raises SystemExit with its own code, as it would run directly.
    """
    if script not in ZOO_SCRIPTS:
        raise UserError(f"unknown script {script!r}; valid: {', '.join([*ZOO_SCRIPTS, 'score'])}")
    _require_rl_zoo3()
    keep_torch_threads()
    module = ZOO_SCRIPTS[script]
    saved = sys.argv
    sys.argv = [module, *args]
    try:
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    finally:
        sys.argv = saved


def keep_torch_threads() -> None:
    """Start numba's thread pool now, then pin torch to the thread count it had.

    torch, unless ``torch.set_num_threads`` was called, uses OpenMP's thread count, and starting
    numba's OpenMP layer (the env's first ``numba.get_num_threads()``, when it is made) raises that to
    ``NUMBA_NUM_THREADS`` (the number of cores): under ``OMP_NUM_THREADS=1`` rl-zoo3 (which calls
    ``set_num_threads`` only with ``--num-threads``) trained with 2 torch threads, which on a 2-core
    machine with the other core busy slows every gradient step many times (docs/ecosystem.md). Once
    started here, before the script makes its envs, the pool is not started again.
    """
    import torch

    threads = torch.get_num_threads()
    numba.get_num_threads()  # starts the threading layer (once per process)
    torch.set_num_threads(threads)


def has_rl_zoo3() -> bool:
    """Whether rl-zoo3 is importable (it is an optional dependency)."""
    return importlib.util.find_spec("rl_zoo3") is not None


def _require_rl_zoo3() -> None:
    try:
        import rl_zoo3  # noqa: F401
    except ImportError:
        raise UserError("rl-zoo3 is not installed: pip install rl_zoo3 (see docs/ecosystem.md)") from None


def find_run(folder: str | Path, algo: str, exp_id: int = 0, env_id: str = "QuadHover-v0") -> Path:
    """rl-zoo's run directory ``folder/algo/env_id_<exp_id>`` (exp_id 0: the newest)."""
    root = Path(folder) / algo
    runs = sorted((int(p.name.rsplit("_", 1)[1]), p) for p in root.glob(f"{env_id}_*")
                  if p.name.rsplit("_", 1)[1].isdigit())
    if exp_id == 0:
        if not runs:
            raise UserError(f"no rl-zoo run of {env_id} in {root}")
        return runs[-1][1]
    for i, p in runs:
        if i == exp_id:
            return p
    raise UserError(f"no run {env_id}_{exp_id} in {root}")


def load_zoo_policy(run: Path, algo: str, checkpoint: int | None = None, untrained: bool = False,
                    env_id: str = "QuadHover-v0"):
    """A ``predict`` policy (:class:`agents.training.policies.NormalizedSB3Policy`) from an rl-zoo run.

    The model is ``run/<env_id>.zip`` (or the checkpoint ``rl_model_<steps>_steps.zip``) and its
    observation normaliser ``run/<env_id>/vecnormalize.pkl`` (``rl_model_vecnormalize_<steps>_steps.pkl``).
    ``untrained``: the same algorithm and policy architecture, freshly initialised (seed 0), with an
    identity normaliser.
    """
    from rl_zoo3.utils import ALGOS

    if algo not in ALGOS:
        raise UserError(f"unknown algo {algo!r}; valid: {', '.join(ALGOS)}")
    cls = ALGOS[algo]
    if untrained:
        return NormalizedSB3Policy(_untrained_model(run, cls, env_id), _IdentityNormalizer(), name=f"{algo}-untrained")
    if checkpoint is None:
        model_path, stats_path = run / f"{env_id}.zip", run / env_id / "vecnormalize.pkl"
    else:
        model_path = run / f"rl_model_{checkpoint}_steps.zip"
        stats_path = run / f"rl_model_vecnormalize_{checkpoint}_steps.pkl"
    if not model_path.is_file():
        raise UserError(f"model file not found: {model_path}")
    model = cls.load(model_path, device="cpu", **_no_buffer(cls))
    if stats_path.is_file():
        with open(stats_path, "rb") as f:
            normalizer = pickle.load(f)
        normalizer.training = False
    elif _run_hyperparams(run, env_id).get("normalize"):
        # rl-zoo3's checkpoints do not save the VecNormalize statistics of their time; the final
        # ones would give the checkpoint inputs it never saw
        raise UserError(f"no observation statistics for {model_path.name} (rl-zoo3 saves them only with "
                        f"the final model, {env_id}/vecnormalize.pkl): score the final model")
    else:
        normalizer = _IdentityNormalizer()  # trained without normalize
    try:
        options = EnvOptions.create(**_run_env_kwargs(run, env_id))
    except (TypeError, ValueError) as e:
        raise UserError(f"the env_kwargs of {run / env_id} are not QuadHover's env options: {e}") from None
    return NormalizedSB3Policy(model, normalizer, name=f"{algo}:{model_path.name}", env_options=options)


def _run_env_kwargs(run: Path, env_id: str) -> dict:
    """The env keywords the run was trained with: ``--env-kwargs`` (``args.yml``) if given, else the
    hyperparameter file's ``env_kwargs`` (``config.yml``). Of these, the policy is flown with its
    ``"policy"`` options (:func:`quadhover_env.options.policy_options`: action_history, error_integral,
    frame_skip)."""
    args = run / env_id / "args.yml"
    given = dict(read_zoo_yaml(args)).get("env_kwargs") if args.is_file() else None
    kwargs = given if given else _run_hyperparams(run, env_id).get("env_kwargs") or {}
    if isinstance(kwargs, str):
        kwargs = eval(kwargs)  # noqa: S307  (rl-zoo's own files; it evaluates the same strings)
    return dict(kwargs)


def _no_buffer(cls) -> dict:
    """Off-policy algorithms: a replay buffer of 1 (scoring needs none)."""
    return {"buffer_size": 1} if "buffer_size" in inspect.signature(cls.__init__).parameters else {}


def _run_hyperparams(run: Path, env_id: str) -> dict:
    """The hyperparameters rl-zoo3 saved in ``run/<env_id>/config.yml``."""
    config = run / env_id / "config.yml"
    if not config.is_file():
        raise UserError(f"run configuration not found: {config}")
    return dict(read_zoo_yaml(config))


def _zoo_safe_loader():
    """``yaml.SafeLoader`` plus the two Python tags rl-zoo3's files hold, built as plain data: an OrderedDict
    (``!!python/object/apply:collections.OrderedDict``, config.yml) as a dict and ``!!python/tuple`` as a tuple.
    Any other Python tag is an error (no object is built, no code runs)."""
    import yaml

    class ZooSafeLoader(yaml.SafeLoader):
        pass

    def ordered_dict(loader, node):
        args = loader.construct_sequence(node, deep=True)
        pairs = args[0] if args else []
        if not all(isinstance(p, (list, tuple)) and len(p) == 2 for p in pairs):
            raise yaml.constructor.ConstructorError(None, None, "an OrderedDict of other than key-value pairs",
                                                    node.start_mark)
        return dict((k, v) for k, v in pairs)

    ZooSafeLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_dict)
    ZooSafeLoader.add_constructor("tag:yaml.org,2002:python/tuple",
                                  lambda loader, node: tuple(loader.construct_sequence(node, deep=True)))
    return ZooSafeLoader


def read_zoo_yaml(path: Path):
    """An rl-zoo3 YAML file (``args.yml``, ``config.yml``), read without building Python objects where the file
    allows it (:func:`_zoo_safe_loader`). A file that needs more (other ``!!python/...`` tags) is read with
    PyYAML's unsafe loader, as rl-zoo3 itself does, after a message on stderr: such a log folder is
    trusted like code (docs/ecosystem.md, "Trust")."""
    import yaml

    text = path.read_text()
    try:
        return yaml.load(text, Loader=_zoo_safe_loader())  # noqa: S506  (a SafeLoader subclass)
    except yaml.constructor.ConstructorError as e:
        print(f"{path}: holds Python objects a safe YAML loader does not build ({' '.join(str(e.problem).split())}); "
              "reading it with PyYAML's unsafe loader, as rl-zoo3 does: only do this for log folders you trust",
              file=sys.stderr)
        return yaml.load(text, Loader=yaml.UnsafeLoader)  # noqa: S506


def _untrained_model(run: Path, cls, env_id: str):
    """``cls`` freshly initialised (seed 0) with the policy and architecture in the run's ``config.yml``."""
    import torch.nn as nn  # noqa: F401  (rl-zoo's policy_kwargs strings name nn.Tanh etc.)
    from stable_baselines3.common.vec_env import DummyVecEnv

    hp = _run_hyperparams(run, env_id)
    policy_kwargs = hp.get("policy_kwargs") or {}
    if isinstance(policy_kwargs, str):
        policy_kwargs = eval(policy_kwargs)  # as rl-zoo3 does with the same string
    env = DummyVecEnv([lambda: gym.make(env_id)])
    return cls(hp.get("policy", "MlpPolicy"), env, seed=0, policy_kwargs=policy_kwargs, device="cpu", **_no_buffer(cls))


class _IdentityNormalizer:
    """Stands in for VecNormalize when a run was trained without observation normalisation."""

    def normalize_obs(self, obs):
        return obs


def score_run(algo: str, folder: str | Path, scenario: str = "hover", episodes: int = 10, seed: int = 0,
              exp_id: int = 0, checkpoint: int | None = None, untrained: bool = False) -> dict:
    """The scorecard summary (:func:`quadhover_env.scoring.summarize`) of an rl-zoo agent."""
    policy = load_zoo_policy(find_run(folder, algo, exp_id), algo, checkpoint, untrained)
    seeds = seeds_for(episodes, seed)
    _, scores = evaluate_policy(policy, scenario, seeds)
    return summarize(scores)


def _score_main(argv: Sequence[str]) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.experiments.zoo score",
                                description="QuadHover scorecard of an agent trained by rl-zoo3.")
    p.add_argument("--algo", required=True, help="rl-zoo algorithm (ppo, sac, td3, ...)")
    p.add_argument("-f", "--folder", default="logs", help="rl-zoo log folder (its --log-folder)")
    p.add_argument("--exp-id", type=int, default=0, help="run number (0: the newest)")
    p.add_argument("--checkpoint", type=int, default=None, help="score rl_model_<steps>_steps.zip instead")
    p.add_argument("--untrained", action="store_true", help="score a freshly initialised agent instead")
    p.add_argument("--scenario", default="hover")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="write the full summary here as JSON")
    a = p.parse_args(argv)
    _require_rl_zoo3()
    keep_torch_threads()
    summary = score_run(a.algo, a.folder, a.scenario, a.episodes, a.seed, a.exp_id, a.checkpoint, a.untrained)
    line = "  ".join(f"{k}={summary[k].get('mean', float('nan')):.4g}" for k in SCORE_METRICS)
    print(f"{a.algo} {a.scenario} ({a.episodes} episodes): {line}")
    if a.out:
        atomic_write_text(Path(a.out), json.dumps(summary, indent=2))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        scripts = ", ".join([*ZOO_SCRIPTS, "score"])
        usage = f"usage: python -m agents.experiments.zoo SCRIPT [ARGS...]; SCRIPT: {scripts}"
        if not argv:
            print(usage, file=sys.stderr)
            return EXIT_USAGE
        print(usage + "\n\n" + __doc__.strip().split("\n\n")[1])
        return 0
    script, rest = argv[0], argv[1:]
    try:
        if script == "score":
            return _score_main(rest)
        run_zoo_script(script, rest)
    except UserError as e:
        print(f"agents.experiments.zoo {script}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_USAGE
    return 0


if __name__ == "__main__":
    sys.exit(main())
