"""The wheel and the sdist carry every file the package loads: a non-editable install flies every shipped policy.

The wheel is built from a copy of the source tree (so no ``build/`` or ``*.egg-info`` is left in the
repository), installed with ``pip install --no-deps`` into a fresh venv outside the repository, and
run from another directory. To stay fast and offline, that venv borrows this environment's installed
dependencies through a ``.pth`` file (a path entry, so this environment's own ``.pth`` files, such as
an editable install of quadhover, are not processed there).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ("pretrained", "pretrained-robust", "pretrained-crazyflie")
"""The trained models shipped in agents/pretrained/ (policy names of agents.policies)."""
DATA_FILES = (
    "agents/pretrained/ppo_quadhover.zip", "agents/pretrained/vecnormalize.pkl",
    "agents/pretrained/PROVENANCE.json",
    "agents/pretrained/robust/ppo_quadhover_robust.zip", "agents/pretrained/robust/vecnormalize.pkl",
    "agents/pretrained/robust/PROVENANCE.json",
    "agents/pretrained/crazyflie/ppo_quadhover_crazyflie.zip", "agents/pretrained/crazyflie/vecnormalize.pkl",
    "agents/pretrained/crazyflie/PROVENANCE.json", "agents/pretrained/crazyflie/randomization.json",
    "agents/hyperparams/ppo.yml", "agents/hyperparams/sac.yml", "agents/hyperparams/td3.yml",
)
IGNORED = shutil.ignore_patterns(".git", ".venv*", "runs", "build", "dist", "*.egg-info", "__pycache__",
                                 ".pytest_cache", ".hypothesis", "*.nbi", "*.nbc")

pytestmark = pytest.mark.slow


def _package_files() -> set[str]:
    """Every non-Python file inside the packages of the source tree (what an install must carry)."""
    files = set()
    for package in ("agents", "quadhover_env", "baselines"):
        for path in (ROOT / package).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix not in (".py", ".pyc", ".nbi",
                                                                                        ".nbc"):
                files.add(path.relative_to(ROOT).as_posix())
    return files


def _clean_env(**extra: str) -> dict[str, str]:
    """This process's environment without anything that would put the repository on ``sys.path``."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    return {**env, **extra}


def _run(args: list[str], cwd: Path, env: dict[str, str], timeout: float = 540) -> subprocess.CompletedProcess:
    res = subprocess.run(args, check=False, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(map(str, args))} exited {res.returncode}:\n{res.stdout}\n{res.stderr}"
    return res


@pytest.fixture(scope="module")
def dists(tmp_path_factory) -> dict[str, Path]:
    """The wheel (``pip wheel --no-deps``) and the sdist (``python -m build --sdist``) of a copy of the tree."""
    base = tmp_path_factory.mktemp("dist")
    src = base / "src"
    shutil.copytree(ROOT, src, ignore=IGNORED)
    out = base / "out"
    env = _clean_env()
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", ".", "-w",
          str(out)], cwd=src, env=env)
    # --skip-dependency-check: the wheel package named in [build-system] is not needed by setuptools >= 70.1
    _run([sys.executable, "-m", "build", "--sdist", "--no-isolation", "--skip-dependency-check", "-o", str(out),
          "."], cwd=src, env=env)
    (wheel,) = out.glob("quadhover-*.whl")
    (sdist,) = out.glob("quadhover-*.tar.gz")
    return {"wheel": wheel, "sdist": sdist}


def test_wheel_and_sdist_list_every_package_data_file(dists):
    needed = _package_files()
    assert set(DATA_FILES) <= needed, "the source tree lost a shipped file"
    wheel = set(zipfile.ZipFile(dists["wheel"]).namelist())
    assert needed <= wheel, f"missing from the wheel: {sorted(needed - wheel)}"
    with tarfile.open(dists["sdist"]) as tar:
        sdist = {name.split("/", 1)[1] for name in tar.getnames() if "/" in name}
    assert needed <= sdist, f"missing from the sdist: {sorted(needed - sdist)}"
    assert "pyproject.toml" in sdist


def test_non_editable_install_flies_every_shipped_policy(dists, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    env = _clean_env(PATH=f"{venv / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}")
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=tmp_path, env=env).stdout.strip())
    here = sysconfig.get_paths()["purelib"]  # this environment's dependencies (numpy, torch, SB3, pip, ...)
    assert Path(here).resolve() != ROOT  # a venv inside the checkout (CI's) is fine: only its packages are added,
    # and a .pth file inside an added path is not run, so the checkout's editable install does not come along
    (site / "_quadhover_test_deps.pth").write_text(here + "\n")
    # --ignore-installed: never touch the quadhover this environment may have (an editable install)
    _run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "--ignore-installed", "--quiet",
          str(dists["wheel"])], cwd=tmp_path, env=env)

    work = tmp_path / "elsewhere"
    work.mkdir()
    code = ("import agents, quadhover_env, baselines, sys; "
            "print(agents.__file__, quadhover_env.__file__, baselines.__file__); "
            "from agents.training.policies import make_policy; "
            "print([make_policy(n).name for n in sys.argv[1:]])")
    where = _run([str(python), "-c", code, *SHIPPED], cwd=work, env=env).stdout
    files, names = where.splitlines()
    for file in files.split():
        assert Path(file).resolve().is_relative_to(site.resolve()), f"imported from outside the venv: {file}"
    assert names == str(["ppo_quadhover", "pretrained-robust", "pretrained-crazyflie"])

    quadhover = str(venv / "bin" / "quadhover")
    res = _run([quadhover, "compare", "--episodes", "1", "--policies", *SHIPPED, "pid", "--scenarios", "gust",
                "--bootstrap", "10", "--no-plots", "--out", str(work / "compare")], cwd=work, env=env)
    assert f"compared {len(SHIPPED) + 1} policies x 1 scenarios x 1 episodes" in res.stdout
    assert (work / "compare" / "scorecard.md").is_file()
    res = _run([quadhover, "evaluate", "--policy", "pretrained-robust", "--episodes", "1",
                "--out", str(work / "evaluate")], cwd=work, env=env)
    assert (work / "evaluate" / "scorecard.json").is_file()
    _run([quadhover, "export", "--policy", "pretrained-robust", "--format", "c", "--out", str(work / "policy.c")],
         cwd=work, env=env)
    options = json.loads((ROOT / "agents/pretrained/robust/env_options.json").read_text())["env_options"]
    size = 12 + 4 * options["action_history"] + 3 * options["error_integral"]  # 10 past actions, the integral: 55
    assert f"#define QUADHOVER_OBS_DIM {size}" in (work / "policy.c").read_text()
