"""Policies by name for ``quadhover evaluate`` / ``compare`` / ``robustness``.

Names: fuzzy, fuzzy-tuned, fuzzy-cascade, pid, lqr, pretrained, pretrained-robust, pretrained-crazyflie,
or PATH.zip.

Every entry returns an object with SB3's ``predict``, so one harness scores them all. A trained SB3
model is wrapped with the observation normaliser it was trained with (``vecnormalize.pkl`` beside
the model, as ``quadhover train`` writes it). The PID, LQR and fuzzy controllers are built from the
vehicle's :class:`QuadParams`: every command that flies a ``--vehicle`` passes
:func:`nominal_params` of it (the named vehicle's own, never those of a perturbed or randomised copy).
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from quadhover_env import EnvOptions, Vehicle, get_vehicle
from quadhover_env.params import QuadParams
from quadhover_env.spaces import N_ACTION, N_INTEGRAL, N_OBS

from .checkpoints import vecnormalize_path_for
from .errors import UserError
from .normalizer import json_path_for, load_normalizer
from .run_options import read_env_options

PRETRAINED_DIR = Path(__file__).parent.parent / "pretrained"
PRETRAINED_MODEL = PRETRAINED_DIR / "ppo_quadhover.zip"
ROBUST_DIR = PRETRAINED_DIR / "robust"
ROBUST_MODEL = ROBUST_DIR / "ppo_quadhover_robust.zip"
CRAZYFLIE_DIR = PRETRAINED_DIR / "crazyflie"
CRAZYFLIE_MODEL = CRAZYFLIE_DIR / "ppo_quadhover_crazyflie.zip"
SHIPPED_MODELS: dict[str, tuple[Path, Path]] = {
    "pretrained": (PRETRAINED_MODEL, PRETRAINED_DIR / "vecnormalize.pkl"),
    "pretrained-robust": (ROBUST_MODEL, ROBUST_DIR / "vecnormalize.pkl"),
    "pretrained-crazyflie": (CRAZYFLIE_MODEL, CRAZYFLIE_DIR / "vecnormalize.pkl"),
}
"""The trained policies shipped in the package: name -> (model .zip, its normaliser)."""


# the baselines are imported when first flown: their numba kernels take ~0.5 s to load
def _fuzzy(variant: str) -> Callable[[QuadParams], object]:
    def make(params: QuadParams):
        from baselines import FuzzyHoverPolicy

        return FuzzyHoverPolicy(variant, params)

    return make


def _pid(params: QuadParams):
    from baselines.pid import PIDHoverPolicy

    return PIDHoverPolicy(params)


def _lqr(params: QuadParams):
    from baselines.lqr import LQRHoverPolicy

    return LQRHoverPolicy(params)


def _fuzzy_cascade(params: QuadParams):
    from baselines.fuzzy_cascade import FuzzyCascadePolicy

    return FuzzyCascadePolicy(params)


def _pretrained(params: QuadParams):
    return load_sb3_policy(PRETRAINED_MODEL)


def _shipped(name: str) -> Callable[[QuadParams], object]:
    def make(params: QuadParams):
        model, normalizer = SHIPPED_MODELS[name]
        policy = load_sb3_policy(model, normalizer)
        policy.name = name
        return policy

    return make


BUILTIN: dict[str, Callable[[QuadParams], object]] = {
    "fuzzy": _fuzzy("paper"),
    "fuzzy-tuned": _fuzzy("tuned"),
    "fuzzy-cascade": _fuzzy_cascade,
    "pid": _pid,
    "lqr": _lqr,
    "pretrained": _pretrained,
    "pretrained-robust": _shipped("pretrained-robust"),
    "pretrained-crazyflie": _shipped("pretrained-crazyflie"),
}
"""Policy names accepted by the CLI (besides a path to a model .zip)."""


class NormalizedSB3Policy:
    """An SB3 model plus its frozen ``VecNormalize`` observation statistics, as a ``predict`` policy.

    ``env_options`` (:class:`quadhover_env.EnvOptions`) are the options it was trained with; every
    harness flies it with their ``"policy"`` ones (its ``action_history`` and ``error_integral``; its
    ``frame_skip``, held by :class:`quadhover_env.hold.ActionHold`): see :func:`quadhover_env.options.policy_options`.
    """

    def __init__(self, model, normalizer, name: str = "ppo", env_options: EnvOptions | None = None):
        self.model = model
        self.normalizer = normalizer
        self.name = name
        self.env_options = env_options if env_options is not None else EnvOptions()
        """The options the model was trained with."""

    def __repr__(self) -> str:
        return f"NormalizedSB3Policy({self.name!r})"

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3's ``predict`` on the raw observation (normalised here as in training)."""
        obs = self.normalizer.normalize_obs(np.asarray(observation, dtype=np.float32))
        actions, state = self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        return np.asarray(actions, dtype=np.float32), state


def load_sb3_policy(path: str | Path, normalizer_path: str | Path | None = None) -> NormalizedSB3Policy:
    """Load a PPO or SAC ``.zip`` and the observation normaliser saved with it.

    The normaliser is ``vecnormalize.pkl`` beside ``model.zip``, ``best_vecnormalize.pkl`` beside
    ``best_model.zip`` and the matching ``*_vecnormalize_<steps>_steps.pkl`` beside a checkpoint
    (:func:`agents.training.checkpoints.vecnormalize_path_for`); its JSON twin (``.json`` for ``.pkl``,
    :mod:`agents.training.normalizer`) is read instead when it is there, so no pickle is opened.

    Raises :class:`UserError` naming the file if it is missing or not a readable model.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"model file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise UserError(f"not an SB3 model (.zip) file, or corrupt: {path}")
    normalizer_path = Path(normalizer_path) if normalizer_path else vecnormalize_path_for(path)
    from stable_baselines3 import PPO, SAC  # torch: only when a model is loaded

    model = None
    errors = []
    for cls in (PPO, SAC):
        try:
            model = cls.load(path, device="cpu")
            break
        except Exception as exc:  # SB3 raises many kinds for a wrong or corrupt file
            errors.append(f"{type(exc).__name__}: {exc}")
    if model is None:
        raise UserError(f"cannot load model {path}: {errors[-1].splitlines()[0]}")
    if not normalizer_path.is_file() and not json_path_for(normalizer_path).is_file():
        raise UserError(f"observation normaliser not found for {path}: expected {normalizer_path} "
                        "(quadhover train saves it beside the model)")
    normalizer = load_normalizer(normalizer_path)  # vecnormalize.json if there (no pickle read), else the .pkl
    options = read_env_options(path)
    if options is None:  # a bare SB3 file: its observation size says its action history (and error integral);
        # not its frame skip or integral zone (defaults: 1, none), which only env_options.json beside it keeps
        shape = model.observation_space.shape
        assert shape is not None  # a Box
        extra = max(int(np.prod(shape)) - N_OBS, 0)
        integral = extra % N_ACTION == N_INTEGRAL
        options = EnvOptions(action_history=(extra - N_INTEGRAL * integral) // N_ACTION, error_integral=integral)
    return NormalizedSB3Policy(model, normalizer, name=path.stem, env_options=options)


_EXTERNAL = re.compile(r"^(?P<module>[A-Za-z_]\w*(\.[A-Za-z_]\w*)*):(?P<attr>[A-Za-z_]\w*(\.[A-Za-z_]\w*)*)$")
"""``MODULE:ATTR``: a policy of the user's, imported from the current directory or the installed packages."""


def check_policy_name(name: str) -> None:
    """UserError naming the valid choices unless ``name`` is built in, a model .zip path or ``MODULE:ATTR``."""
    if name not in BUILTIN and not name.endswith(".zip") and not _EXTERNAL.match(name):
        raise UserError(f"unknown policy {name!r}; valid: {', '.join(BUILTIN)}, a path to a model .zip, "
                        "or MODULE:ATTR (your own: an object with predict, or a factory returning one)")


def nominal_params(vehicle: str | Vehicle | None) -> QuadParams:
    """The :class:`QuadParams` the controllers are built from for ``--vehicle``: the named vehicle's (``None``:
    the ideal one's). ValueError naming the valid names for an unknown one."""
    return get_vehicle(vehicle).params


def make_policy(name: str, params: QuadParams | None = None):
    """A ``predict`` policy from a built-in name, a path to a model .zip, or ``MODULE:ATTR``.

    ``params``: the vehicle the classical and fuzzy controllers are built for (default: the paper's
    ``QuadParams()``); pass :func:`nominal_params` of the experiment's vehicle. A trained model ignores it.

    ``MODULE:ATTR`` (say ``my_ctrl:make``) imports MODULE from the current directory or the installed
    packages and takes its attribute ATTR: an object with SB3's ``predict``, or a factory returning
    one, called with the vehicle's :class:`QuadParams` if it takes an argument (else with none).
    """
    params = params if params is not None else QuadParams()
    check_policy_name(name)
    if name in BUILTIN:
        return BUILTIN[name](params)
    if name.endswith(".zip"):
        return load_sb3_policy(name)
    return _external_policy(name, params)


def _external_policy(name: str, params: QuadParams):
    match = _EXTERNAL.match(name)
    assert match is not None
    module_name, attr = match["module"], match["attr"]
    cwd = os.getcwd()
    added = cwd not in sys.path
    if added:  # the console script's sys.path starts at its own folder, not the user's
        sys.path.insert(0, cwd)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        if e.name is not None and module_name.startswith(e.name):
            raise UserError(f"policy {name}: no module named {module_name!r} in {cwd} or the installed packages") \
                from None
        raise UserError(f"policy {name}: importing {module_name} failed: {e}") from None
    except Exception as e:  # the user's module raised while it was imported
        raise UserError(f"policy {name}: importing {module_name} failed: {type(e).__name__}: {e}") from None
    finally:
        if added:
            sys.path.remove(cwd)
    target = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise UserError(f"policy {name}: module {module_name} has no attribute {attr!r}")
        target = getattr(target, part)
    if inspect.isclass(target) or not callable(getattr(target, "predict", None)):
        if not callable(target):
            raise UserError(f"policy {name}: {attr} is neither an object with predict(observation, state, "
                            "episode_start, deterministic) nor a factory returning one")
        try:
            takes_params = _takes_an_argument(target)
            target = target(params) if takes_params else target()
        except UserError:
            raise
        except Exception as e:
            raise UserError(f"policy {name}: the factory {attr} raised {type(e).__name__}: {e}") from None
        if not callable(getattr(target, "predict", None)):
            raise UserError(f"policy {name}: the factory {attr} returned {type(target).__name__}, which has no "
                            "predict(observation, state, episode_start, deterministic)")
    return target


def _takes_an_argument(factory) -> bool:
    """Whether ``factory`` can be called with one positional argument (the vehicle's QuadParams)."""
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):
        return False
    try:
        signature.bind(None)
    except TypeError:
        return False
    return True
