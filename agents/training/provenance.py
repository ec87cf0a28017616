"""Ship a trained model: copy it and its normaliser into the package, with a PROVENANCE.json.

    python -m agents.training.provenance runs/robust_arp_s1 agents/pretrained/robust ppo_quadhover_robust.zip \\
        --log runs/robust_arp_s1.log --note "seed 1 of 3 (0, 1, 2), chosen by ..."

PROVENANCE.json records the command that trained the run (rebuilt from its ``config.json``), the
seed, the steps of the shipped checkpoint and of the run, the wall time, the library versions and
the SHA-256 of every shipped file; ``tests/test_pretrained.py`` checks the hashes against the files.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import pickle
import platform
import re
import shlex
import shutil
from importlib import metadata
from pathlib import Path

from .atomic import atomic_write, atomic_write_text
from .config import TrainConfig, flatten, legacy_train_config
from .normalizer import json_path_for, save_normalizer_json

_LIBRARIES = ("numpy", "torch", "stable_baselines3", "gymnasium", "numba", "scipy")
_NOT_IN_COMMAND = ("resume", "overwrite", "progress_bar")


def train_command(config: dict) -> str:
    """The ``quadhover train`` command line of a run's ``config.json`` (read as
    :func:`~agents.training.config.legacy_train_config` reads it): every option that differs from
    its default, in the order of ``quadhover train --help``."""
    cfg = legacy_train_config(config)
    defaults = flatten(TrainConfig())
    parts = ["quadhover train"]
    for key, value in flatten(cfg).items():
        if key in _NOT_IN_COMMAND or value == defaults[key]:
            continue
        shown = ",".join(map(str, value)) if isinstance(value, tuple) else str(value)
        if isinstance(value, bool):
            parts.append(f"--{'' if value else 'no-'}{key.replace('_', '-')}")
        else:
            parts.append(f"--{key.replace('_', '-')} {shlex.quote(shown)}")
    return " ".join(parts + ["--no-progress-bar"])


def _wall_time(log: Path | None) -> float | None:
    if log is None or not log.is_file():
        return None
    m = re.search(r"trained [\d,]+ steps in ([\d.]+) s", log.read_text())
    return float(m.group(1)) if m else None


def ship(run: Path, dest: Path, model_name: str, log: Path | None = None, note: str = "", final: bool = False) -> dict:
    """Copy the run's best model (``final``: its final ``model.zip``) and normaliser into ``dest``, with
    ``env_options.json``, the normaliser's JSON twin and PROVENANCE.json."""
    from stable_baselines3 import PPO  # torch: only when a model is shipped

    config = json.loads((run / "config.json").read_text())
    dest.mkdir(parents=True, exist_ok=True)
    model, normaliser = dest / model_name, dest / "vecnormalize.pkl"
    prefix = "" if final else "best_"
    src_model, src_normaliser = run / f"{prefix}model.zip", run / f"{prefix}vecnormalize.pkl"
    for src, dst in ((src_model, model), (src_normaliser, normaliser)):
        atomic_write(dst, functools.partial(shutil.copyfile, src))
        dst.chmod(0o644)  # package data: readable by every user
    if (run / "env_options.json").is_file():  # the options it was trained with, read beside the model
        atomic_write(dest / "env_options.json", functools.partial(shutil.copyfile, run / "env_options.json"))
        (dest / "env_options.json").chmod(0o644)
    with open(normaliser, "rb") as f:  # the same statistics without a pickle, read in preference by make_policy
        json_twin = save_normalizer_json(pickle.load(f), json_path_for(normaliser))
    json_twin.chmod(0o644)
    versions = {}
    for lib in _LIBRARIES:
        try:
            versions[lib] = metadata.version(lib.replace("_", "-"))
        except metadata.PackageNotFoundError:
            pass
    versions["python"] = platform.python_version()
    steps = int(PPO.load(model, device="cpu").num_timesteps)
    prov = {
        "command": train_command(config),
        "files": {model.name: f"{src_model} (" + ("the run's final model" if final else "the best training evaluation")
                  + f", at {steps:,} steps)",
                  normaliser.name: f"{src_normaliser} (the normaliser saved with it)"},
        "sha256": {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in (model, normaliser)},
        "seed": config["seed"],
        "timesteps": steps,
        "run_timesteps": config["timesteps"],
        "machine": "2-core CPU, torch.set_num_threads(1)",
        "wall_time_s": _wall_time(log),
        "library_versions": versions,
        "config": config,
        "selection": "the run's final model" if final else
                     "best_model = fewest crashes, then highest mean reward, over the training evaluations every "
                     f"{config['eval_freq']:,} steps on seeds {config['eval_seed']}-"
                     f"{config['eval_seed'] + config['n_eval_episodes'] - 1} "
                     "of each scenario, flown on the training distribution (disjoint from the scored seeds 0-19)",
        "note": note,
    }
    atomic_write_text(dest / "PROVENANCE.json", json.dumps(prov, indent=2) + "\n")
    (dest / "PROVENANCE.json").chmod(0o644)
    return prov


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("dest", type=Path)
    ap.add_argument("model_name")
    ap.add_argument("--log", type=Path)
    ap.add_argument("--note", default="")
    ap.add_argument("--final", action="store_true", help="ship the run's final model.zip, not its best_model.zip")
    args = ap.parse_args()
    prov = ship(args.run, args.dest, args.model_name, args.log, args.note, args.final)
    print(json.dumps({k: prov[k] for k in ("command", "timesteps", "wall_time_s", "sha256")}, indent=2))


if __name__ == "__main__":
    main()
