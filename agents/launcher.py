"""The ``quadhover`` console script: checks that the ``agents`` extra is installed, then runs :mod:`agents.cli`.

``pip install quadhover`` installs the environment and the baselines only (no torch); the CLI trains and
loads SB3 agents, so without ``pip install "quadhover[agents]"`` it says so in one line (exit 2).
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Sequence

AGENTS_EXTRA = ("torch", "stable_baselines3", "tqdm", "rich")
"""Import names of the ``agents`` extra's packages (pyproject.toml ``[project.optional-dependencies]``)."""


def missing_agents_packages() -> list[str]:
    """The packages of the ``agents`` extra that cannot be imported here (blocked or not installed)."""
    missing = []
    for name in AGENTS_EXTRA:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    return missing


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``quadhover``: exit 2 with a one-line error if the agents extra is missing."""
    missing = missing_agents_packages()
    if missing:
        print(f"quadhover: error: the CLI needs the agents extra ({', '.join(missing)} missing): "
              f"pip install \"quadhover[agents]\"", file=sys.stderr)
        return 2
    from .cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    sys.exit(main())
