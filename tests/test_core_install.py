"""The environment and the baselines work without the agents extra (no torch, no stable-baselines3)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = None

ROOT = Path(__file__).resolve().parents[1]

# a meta-path finder that refuses the agents extra's packages, as if they were not installed
BLOCKER = textwrap.dedent("""
    import sys
    BLOCKED = ("torch", "stable_baselines3", "tqdm", "rich")
    class Blocker:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)
            return None
    sys.meta_path.insert(0, Blocker())
    for name in list(sys.modules):
        if name.split(".")[0] in BLOCKED:
            del sys.modules[name]
""")


def _run(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-c", BLOCKER + textwrap.dedent(code)], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)


def test_env_and_baselines_fly_without_torch():
    res = _run("""
        import numpy as np
        import gymnasium as gym
        import quadhover_env
        from baselines import FuzzyHoverPolicy, PIDHoverPolicy
        from quadhover_env.rollout import rollout

        try:
            import torch
        except ImportError:
            pass
        else:
            raise SystemExit("the blocker let torch through")
        env = gym.make("QuadHover-v0", scenario="gust")
        obs, _ = env.reset(seed=0)
        policy = FuzzyHoverPolicy()
        for _ in range(50):
            action, _ = policy.predict(obs)
            obs, reward, terminated, truncated, info = env.step(action)
        assert np.all(np.isfinite(obs)) and not terminated
        traj = rollout(PIDHoverPolicy(), "hover", seeds=[0, 1], max_steps=100)
        assert traj.length.tolist() == [100, 100]
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("torch", "stable_baselines3", "agents"))
        print("loaded:", loaded)
    """)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "loaded: []" in res.stdout


def test_cli_without_the_agents_extra_is_a_one_line_error():
    res = _run("""
        from agents.launcher import main
        sys.exit(main(["compare", "--help"]))
    """)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and 'pip install "quadhover[agents]"' in lines[0] and "torch" in lines[0], res.stderr


def test_core_dependencies_leave_torch_and_sb3_to_the_agents_extra():
    text = (ROOT / "pyproject.toml").read_text()
    if tomllib is None:
        import pytest

        pytest.skip("tomllib needs Python 3.11")
    project = tomllib.loads(text)["project"]
    core = " ".join(project["dependencies"]).lower()
    assert "torch" not in core and "stable-baselines3" not in core
    agents = " ".join(project["optional-dependencies"]["agents"]).lower()
    assert "torch" in agents and "stable-baselines3" in agents
    assert "quadhover[agents]" in project["optional-dependencies"]["dev"]
    assert project["scripts"]["quadhover"] == "agents.launcher:main"
