"""Shared by every test package (tests/quadhover_env, tests/baselines, tests/agents).

Slow tests (training, the CLI in a subprocess, kernels recompiled, chromium, > ~2 s) carry
``@pytest.mark.slow``: ``python -m pytest -m "not slow"`` runs the rest in under two minutes, ``python -m
pytest`` runs everything.

Gymnasium's ``TimeLimit`` is put back after each test module: rl_zoo3, once imported
(tests/agents/experiments/test_rl_zoo.py), replaces it everywhere with a subclass that reports a crash on
the last step as not truncated, which would change what later modules see (tests/quadhover_env/test_env.py).

One check for every run: the project's packages must come from this checkout. An editable install of
another checkout in the same environment would otherwise serve any module name missing here (say, a
module that was renamed) from that checkout, and a test could pass against code that is not this one.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("quadhover_env", "baselines", "agents")


@pytest.fixture(autouse=True, scope="module")
def _gymnasium_time_limit():
    """Restore Gymnasium's ``TimeLimit`` (in every module that binds it) once the test module is done."""
    import gymnasium.envs.registration
    import gymnasium.wrappers
    import gymnasium.wrappers.common

    sites = (gymnasium.wrappers, gymnasium.wrappers.common, gymnasium.envs.registration)
    saved = [(site, site.TimeLimit) for site in sites if hasattr(site, "TimeLimit")]
    yield
    for site, time_limit in saved:
        site.TimeLimit = time_limit


def _foreign_modules() -> list[str]:
    """Modules of the project's packages loaded from outside this checkout."""
    found = []
    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if name.split(".")[0] in PACKAGES and path and not Path(path).resolve().is_relative_to(ROOT):
            found.append(f"{name} ({path})")
    return sorted(found)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    foreign = _foreign_modules()
    if foreign:
        print(f"\nerror: modules imported from outside {ROOT} (run from this checkout, "
              f"with PYTHONPATH={ROOT} if another one is installed): {', '.join(foreign)}", file=sys.stderr)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture
def env_options_cases() -> dict:
    """One non-default value for every field of ``quadhover_env.EnvOptions`` (a new field needs one here:
    tests/quadhover_env/test_options.py checks the keys are the fields)."""
    from quadhover_env import QuadParams, RewardWeights
    from quadhover_env.randomization import Randomization

    return {
        "scenario": ("hover", "gust", "tilted"),
        "vehicle": "realistic",
        "params": QuadParams(m=4.5),
        "randomize": Randomization.from_dict({"m": {"relative": (-0.1, 0.1)}, "delay_steps": (0, 2)}, name="mine"),
        "action_history": 3,
        "error_integral": True,
        "integral_zone": 0.2,  # with error_integral=True (ENV_OPTIONS_NEEDS in test_options.py)
        "frame_skip": 2,
        "reward_weights": RewardWeights(position_l1=4.0, position=0.0),
        "substeps": 2,
    }
