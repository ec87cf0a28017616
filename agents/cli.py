"""The ``quadhover`` command line: one subcommand per config dataclass.

    quadhover train --algo ppo --scenario gust --timesteps 300000 --seed 0 --n-envs 20 --out runs/gust
    quadhover train --resume runs/gust/checkpoints/rl_model_100000_steps.zip --timesteps 200000
    quadhover train --help        # every option, with its field docstring from agents/training/config.py

Adding a subcommand: write its config dataclass (a docstring per field) and a ``run(config)`` function
(in :mod:`agents.training` for the library, :mod:`agents.experiments` for an experiment), and add a
:class:`Subcommand` to :data:`SUBCOMMANDS`. The options are generated from the dataclass by
:func:`agents.training.config.add_dataclass_arguments` (CleanRL style); an option given
on the command line overrides the default (or the base config :attr:`Subcommand.base_config` returns).

Errors in user input (unknown scenario or algorithm, bad numbers, a missing or corrupt ``--resume``
file, a run folder that is taken) print one line on stderr and exit with code 2, never a traceback.
Ctrl-C exits with 130, SIGTERM with 143 (``train`` saves a checkpoint first). Where results go: docs/runs.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from quadhover_env import __version__

from .experiments import compare, replay, reproduce, robustness, sweep
from .experiments.compare import CompareConfig
from .experiments.replay import ReplayConfig
from .experiments.reproduce import ReproduceConfig
from .experiments.robustness import RobustnessConfig
from .experiments.sweep import SweepConfig
from .training import evaluate, export
from .training.config import TrainConfig, add_dataclass_arguments, config_from_args
from .training.errors import UserError
from .training.evaluate import EvaluateConfig
from .training.export import ExportConfig

# agents.training.train (checkpoints, run folders, and SB3 once a run starts) is imported when train runs:
# ``quadhover --help`` and the other subcommands start without it

EXIT_USAGE = 2


class _OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors: ``quadhover train: error: ...`` and exit code 2 (no usage dump)."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {' '.join(message.split())}\n")


# ---- train ---------------------------------------------------------------------------------------
def _train_base_config(given: dict[str, Any]) -> TrainConfig:
    """For ``--resume``: the resumed run's ``config.json`` (required), so its settings carry over; the
    options given then replace fields, and :func:`agents.training.train.check_resume_changes` refuses those that
    may not change. A resumed run writes next to its checkpoint and trains ``--timesteps`` more."""
    resume = given.get("resume")
    if not resume:
        return TrainConfig()
    from .training.train import read_run_config

    run_dir, base = read_run_config(resume)
    return dataclasses.replace(base, out=str(run_dir), overwrite=False, timesteps=TrainConfig.timesteps)


def _run_train(cfg: TrainConfig) -> int:
    from .training.train import run_train

    return run_train(cfg)


def _returning_0(run: Callable[[Any], Any]) -> Callable[[Any], int]:
    """A subcommand's ``run(config)`` that returns nothing, as one returning the exit code 0."""
    def run_0(cfg: Any) -> int:
        run(cfg)
        return 0

    return run_0


@dataclass(frozen=True)
class Subcommand:
    """A CLI subcommand: its config dataclass, the function running it, a one-line help."""

    config: type
    run: Callable[[Any], int]
    help: str
    base_config: Callable[[dict[str, Any]], Any] | None = None
    """Given the options on the command line, the config they modify (default: ``config()``)."""
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None
    """Adds the subcommand's arguments (default: one ``--option`` per config field)."""


SUBCOMMANDS: dict[str, Subcommand] = {
    "train": Subcommand(TrainConfig, _run_train, "train an SB3 agent (PPO or SAC) on the batched env",
                        _train_base_config),
    "evaluate": Subcommand(EvaluateConfig, _returning_0(evaluate.run),
                           "score one policy on seeded episodes of one scenario"),
    "compare": Subcommand(CompareConfig, _returning_0(compare.run),
                          "every policy on identical seeded episodes of every scenario: table and plots"),
    "robustness": Subcommand(RobustnessConfig, _returning_0(robustness.run),
                             "every policy under a grid of vehicle and wind perturbations: table and plots"),
    "reproduce": Subcommand(ReproduceConfig, _returning_0(reproduce.run),
                            "the paper's hover and gust experiments: Fig 13/14-style plots, paper-vs-ours table"),
    "sweep": Subcommand(SweepConfig, sweep.run,
                        "a grid or Optuna search of train runs on Ray Tune (local or a cluster), rliable-style report"),
    "replay": Subcommand(ReplayConfig, _returning_0(replay.run),
                         "one HTML page playing several policies' flights of one seeded episode in 3D",
                         add_arguments=replay.add_arguments),
    "export": Subcommand(ExportConfig, export.run,
                         "a trained PPO policy as an ONNX model or one dependency-free C file"),
}
"""Subcommand name -> :class:`Subcommand`."""


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="quadhover", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"quadhover {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="{" + ",".join(SUBCOMMANDS) + "}")
    for name, command in SUBCOMMANDS.items():
        doc = (command.config.__doc__ or "").strip()
        p = sub.add_parser(name, help=command.help, description=doc)
        if command.add_arguments is not None:
            command.add_arguments(p)
        else:
            add_dataclass_arguments(p, command.config)
    return parser


EVALUATING = ("evaluate", "compare", "robustness", "reproduce", "replay", "export")
"""Commands that only run policies: torch gets one thread (set before torch is imported) unless
OMP_NUM_THREADS says otherwise. The networks are tiny; on 2 cores torch's default of 2 threads made
`quadhover robustness` 4x slower (456 s against 113 s for the default grid)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``quadhover``; returns (and, as a script, exits with) the exit code."""
    parser = build_parser()
    args = vars(parser.parse_args(argv))
    name = args.pop("command", None)
    if name is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    if name in EVALUATING and "torch" not in sys.modules:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
    command = SUBCOMMANDS[name]
    try:
        base = command.base_config(args) if command.base_config else None
        cfg = config_from_args(command.config, args, base)
        return command.run(cfg)
    except UserError as e:
        print(f"quadhover {name}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as e:  # e.g. --out names a file, or a directory that cannot be created
        where = f": {e.filename}" if getattr(e, "filename", None) else ""
        print(f"quadhover {name}: error: {e.strerror or e}{where}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"quadhover {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
