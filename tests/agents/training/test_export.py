"""``quadhover export``: the ONNX model and the compiled C file compute ``predict(obs, deterministic=True)``.

Every shipped policy and a freshly trained thrust-mean model are exported through the CLI, then
onnxruntime's and the compiled C's actions are compared with the policy's own on 1000 observations
recorded by flying that policy (gust and turbulence, two seeds each; the realistic vehicle for the
robust one and the Crazyflie for the Crazyflie one, whose observations carry their 10-step action history
and error integral; the tiny one sees its 2-step history and its error integral).
"""

from __future__ import annotations

import ctypes
import hashlib
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.cli import main
from agents.training.export import c_source, onnx_model, policy_weights
from agents.training.policies import make_policy
from quadhover_env.options import policy_options
from quadhover_env.rollout import rollout

ort = pytest.importorskip("onnxruntime")
onnx = pytest.importorskip("onnx")

ROOT = Path(__file__).resolve().parents[3]
TOL = 1e-5
"""Absolute tolerance on every action component."""
pytestmark = pytest.mark.slow  # trains a tiny model, records flights and compiles C

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (cc)")
CFLAGS = ["-O2", "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"]
TINY_THRUST_MEAN = ["--n-envs", "4", "--n-steps", "64", "--batch-size", "64", "--n-epochs", "1", "--net-arch", "16,8",
                    "--activation", "relu", "--action-history", "2", "--error-integral",
                    "--integral-zone", "2", "--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress-bar",
                    "--verbose", "0"]
MEASURED: dict[tuple[str, str], float] = {}
"""(policy, format) -> max abs difference from predict (printed with pytest -s)."""


class _Recorder:
    """Flies a policy and keeps every observation it was given."""

    def __init__(self, policy):
        self.policy = policy
        self.env_options = policy.env_options  # flown with the policy's own options
        self.observations: list[np.ndarray] = []

    def predict(self, observation, **kwargs):
        self.observations.append(np.array(observation, dtype=np.float32))
        return self.policy.predict(observation, **kwargs)


def recorded_observations(policy, vehicle: str, n: int = 1000) -> np.ndarray:
    """``n`` observations spread evenly over the policy's own flights of gust and turbulence, seeds 0-1
    (and further pairs of seeds while the flights, cut short by crashes, have fewer than ``n``)."""
    recorder = _Recorder(policy)
    for first in range(0, 20, 2):
        for scenario in ("gust", "turbulence"):
            rollout(recorder, scenario, [first, first + 1], vehicle=vehicle)
        if len(np.unique(np.concatenate(recorder.observations), axis=0)) >= n:
            break
    obs = np.concatenate(recorder.observations)
    obs = obs[np.sort(np.unique(obs, axis=0, return_index=True)[1])]  # a crashed episode's last one repeats
    assert len(obs) >= n and np.all(np.isfinite(obs))
    return np.ascontiguousarray(obs[np.linspace(0, len(obs) - 1, n).round().astype(int)])


@pytest.fixture(scope="module")
def cases(tmp_path_factory) -> dict[str, tuple[str, object, np.ndarray]]:
    """name -> (--policy, the loaded policy, its 1000 recorded observations)."""
    run = tmp_path_factory.mktemp("tiny") / "run"
    assert main(["train", "--scenario", "gust,turbulence", "--timesteps", "512", "--seed", "1", "--out", str(run),
                 *TINY_THRUST_MEAN]) == 0
    out = {}
    for name, spec, vehicle in (("pretrained", "pretrained", "ideal"),
                                ("pretrained-robust", "pretrained-robust", "realistic"),
                                ("pretrained-crazyflie", "pretrained-crazyflie", "crazyflie"),
                                ("tiny-thrust-mean", str(run / "model.zip"), "ideal")):
        policy = make_policy(spec)
        out[name] = (spec, policy, recorded_observations(policy, vehicle))
    return out


@pytest.fixture(scope="module")
def export_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("export")


def export(spec: str, fmt: str, folder: Path) -> Path:
    out = folder / f"{re.sub(r'[^A-Za-z0-9]+', '_', spec)}.{fmt}"
    if not out.exists():
        assert main(["export", "--policy", spec, "--format", fmt, "--out", str(out)]) == 0
    return out


def onnx_actions(path: Path | bytes, obs: np.ndarray) -> np.ndarray:
    session = ort.InferenceSession(path if isinstance(path, bytes) else str(path), providers=["CPUExecutionProvider"])
    return session.run(["action"], {"observation": obs})[0]


def compile_library(source: Path) -> ctypes.CDLL:
    lib = source.with_suffix(".so")
    subprocess.run([CC, *CFLAGS, "-shared", "-fPIC", "-o", str(lib), str(source), "-lm"], check=True,
                   capture_output=True, text=True, timeout=120)
    return ctypes.CDLL(str(lib))


def c_actions(lib: ctypes.CDLL, obs: np.ndarray, n_action: int = 4) -> np.ndarray:
    f = lib.quadhover_policy
    f.restype = None
    f.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]
    out = np.zeros((len(obs), n_action), dtype=np.float32)
    for i, row in enumerate(obs):
        row = np.ascontiguousarray(row, dtype=np.float32)
        f(row.ctypes.data_as(f.argtypes[0]), out[i].ctypes.data_as(f.argtypes[1]))
    return out


def expected(policy, obs: np.ndarray) -> np.ndarray:
    actions, _ = policy.predict(obs, deterministic=True)
    return np.asarray(actions, dtype=np.float32)


POLICIES = ("pretrained", "pretrained-robust", "pretrained-crazyflie", "tiny-thrust-mean")


def test_recorded_observations_cover_both_deterministic_actions_and_the_action_history(cases):
    from agents.training.thrust_mean import ThrustMeanPolicy

    assert type(cases["pretrained"][1].model.policy).__name__ == "ActorCriticPolicy"
    assert isinstance(cases["tiny-thrust-mean"][1].model.policy, ThrustMeanPolicy)
    # the train default: the export says to hold each action
    assert cases["tiny-thrust-mean"][1].env_options.frame_skip == 2
    for name in ("pretrained", "pretrained-robust", "pretrained-crazyflie", "tiny-thrust-mean"):
        options = policy_options(cases[name][1])
        k = options["action_history"]
        obs = cases[name][2]
        assert obs.shape == (1000, 12 + 4 * k + 3 * options["error_integral"])
        assert np.unique(obs, axis=0).shape[0] == 1000
        if k:
            assert np.ptp(obs[:, 12:12 + 4 * k], axis=0).min() > 0.01  # the action history moves
        if options["error_integral"]:
            assert np.ptp(obs[:, -3:], axis=0).min() > 0.01  # and so does the error integral


@pytest.mark.parametrize("name", POLICIES)
def test_onnx_equals_predict_on_recorded_flights(name, cases, export_dir):
    spec, policy, obs = cases[name]
    got = onnx_actions(export(spec, "onnx", export_dir), obs)
    want = expected(policy, obs)
    assert got.shape == want.shape == (1000, 4) and got.dtype == np.float32
    MEASURED[(name, "onnx")] = diff = float(np.abs(got - want).max())
    print(f"\n{name} onnx: max abs difference {diff:.3g}")
    assert diff <= TOL


@needs_cc
@pytest.mark.parametrize("name", POLICIES)
def test_compiled_c_equals_predict_on_recorded_flights(name, cases, export_dir):
    spec, policy, obs = cases[name]
    got = c_actions(compile_library(export(spec, "c", export_dir)), obs)
    want = expected(policy, obs)
    MEASURED[(name, "c")] = diff = float(np.abs(got - want).max())
    print(f"\n{name} c: max abs difference {diff:.3g}")
    assert diff <= TOL


def test_thrust_mean_export_holds_through_the_clip_region(cases, tmp_path):
    """A tiny model's means stay near 0: scale its output layer and vary sigma so that mu runs far past
    +-1 and the clipped Gaussian's tails matter.

    Where the thrust-mean action comes within 0.01 of -1 (mu several sigma below -1: the rotor commanded
    off) the closed form takes the square root of a difference of nearly equal float32 numbers, and
    torch's own float32 result is then off by up to 4e-4 from the exact (float64) value; no float32
    implementation can match it to 1e-5 there, so those components are held to 1e-3.
    """
    import torch as th

    spec, _, obs = cases["tiny-thrust-mean"]
    policy = make_policy(spec)  # a fresh copy to modify
    net = policy.model.policy
    with th.no_grad():
        net.action_net.weight.mul_(40.0)
        net.action_net.bias.copy_(th.tensor([-1.2, -0.3, 0.4, 1.3]))
        net.log_std.copy_(th.tensor([-3.0, -1.5, -0.5, 0.5]))
        mu = net.action_net(net.mlp_extractor.forward_actor(th.as_tensor(policy.normalizer.normalize_obs(obs))))
    assert (mu.abs() > 1).float().mean() > 0.2 and (mu.abs() < 1).float().mean() > 0.2
    weights = policy_weights(policy, spec)
    want = expected(policy, obs)
    assert np.abs(want).max() == 1.0 and (np.abs(want) < 1).mean() > 0.2
    conditioned = want > -0.99
    assert conditioned.mean() > 0.5
    got = {"onnx": onnx_actions(onnx_model(weights).SerializeToString(), obs)}
    if CC is not None:
        source = tmp_path / "scaled.c"
        source.write_text(c_source(weights))
        got["c"] = c_actions(compile_library(source), obs)
    for fmt, actions in got.items():
        diff = np.abs(actions - want)
        MEASURED[("scaled-thrust-mean", fmt)] = float(diff[conditioned].max())
        print(f"\nscaled thrust-mean {fmt}: max abs difference {diff[conditioned].max():.3g} "
              f"(within 0.01 of -1: {diff[~conditioned].max():.3g})")
        assert diff[conditioned].max() <= TOL and diff.max() <= 1e-3, fmt


def test_exports_say_their_layout_and_provenance(cases, export_dir):
    spec = cases["pretrained-robust"][0]
    model = onnx.load(str(export(spec, "onnx", export_dir)))
    meta = {p.key: p.value for p in model.metadata_props}
    options = policy_options(cases["pretrained-robust"][1])
    size = 12 + 4 * options["action_history"] + 3 * options["error_integral"]
    assert meta["observation_size"] == str(size) and meta["action_history"] == str(options["action_history"])
    assert meta["frame_skip"] == str(options["frame_skip"])
    assert meta["deterministic_action"] in ("mean", "thrust_mean")
    sha = hashlib.sha256((ROOT / "agents/pretrained/robust/ppo_quadhover_robust.zip").read_bytes()).hexdigest()
    assert sha in meta["provenance"] and f"--action-history {options['action_history']}" in meta["provenance"]
    assert [i.name for i in model.graph.input] == ["observation"] and [o.name for o in model.graph.output] == ["action"]

    source = export(spec, "c", export_dir).read_text()
    header = _unwrapped(source[: source.index("*/")])
    k = options["action_history"]
    integrals = " + 3 error integrals" if options["error_integral"] else ""
    for text in (f"{size} floats = 12 + 4 * action_history (action_history = {k}){integrals}",
                 "obs[11] body yaw rate r (rad/s)", f"obs[12 + 4 j .. 15 + 4 j], j = 0..{k - 1}",
                 "action[0..3]: rotors 1 (left)", sha,
                 "void quadhover_policy(const float *obs, float *action);"):
        assert text in header, text
    assert re.findall(r"#include <(.*)>", source) == ["math.h"]
    assert not re.search(r"\b(malloc|calloc|free|static float [a-z_]+\[)", source)  # no allocation, no mutable state

    tiny = _unwrapped(export(cases["tiny-thrust-mean"][0], "c", export_dir).read_text())
    assert "thrust-mean action" in tiny and "called every 2 control periods" in tiny and "relu" in tiny
    assert "#define QUADHOVER_FRAME_SKIP 2" in tiny
    # the tiny model sees its error integral: 12 + 4 x 2 + 3 floats, the integrals last
    assert "23 floats = 12 + 4 * action_history (action_history = 2) + 3 error integrals" in tiny
    assert "obs[20 .. 22]: the time integrals of obs[0], obs[1], obs[2]" in tiny
    assert "every control period while its magnitude is at most 2 m (else nothing)" in tiny  # its integral zone
    assert "#define QUADHOVER_OBS_DIM 23" in tiny
    tiny_onnx = onnx.load(str(export(cases["tiny-thrust-mean"][0], "onnx", export_dir)))
    meta = {p.key: p.value for p in tiny_onnx.metadata_props}
    assert (meta["observation_size"], meta["action_history"], meta["error_integral"]) == ("23", "2", "true")
    assert meta["integral_zone"] == "2"


def _unwrapped(comment: str) -> str:
    """A C comment's text with its wrapped lines joined."""
    return re.sub(r"\s*\n \*\s*", " ", comment)


@needs_cc
def test_docs_example_compiles_and_prints_the_action(cases, export_dir, tmp_path):
    text = (ROOT / "docs/export.md").read_text()
    example = re.search(r"```c\n(.*?)```", text, re.DOTALL).group(1)
    assert len(example.strip().splitlines()) <= 16
    (tmp_path / "example.c").write_text(example)
    spec, policy, _ = cases["pretrained"]
    program = tmp_path / "example"
    subprocess.run([CC, *CFLAGS, "-o", str(program), str(tmp_path / "example.c"), str(export(spec, "c", export_dir)),
                    "-lm"], check=True, capture_output=True, text=True, timeout=120)
    printed = subprocess.run([str(program)], check=True, capture_output=True, text=True, timeout=30).stdout
    got = np.array([float(v) for v in printed.split()], dtype=np.float32)
    obs = np.zeros((1, 12), dtype=np.float32)
    obs[0, 2] = 0.5  # the example's observation: 0.5 m below the target, level and still
    assert np.abs(got - expected(policy, obs)[0]).max() <= 1e-5


# ---- errors: one line, exit code 2 ------------------------------------------------------------------------
def _one_line_error(capsys, args: list[str]) -> str:
    try:
        code = main(["export", *args])
    except SystemExit as e:  # argparse's own errors
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err


def test_unknown_policy_is_a_one_line_error(tmp_path, capsys):
    err = _one_line_error(capsys, ["--policy", "nosuch", "--out", str(tmp_path / "p.onnx")])
    assert "unknown policy 'nosuch'" in err and "pretrained-robust" in err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["fuzzy", "fuzzy-cascade", "pid", "lqr"])
def test_classical_controllers_cannot_be_exported(name, tmp_path, capsys):
    err = _one_line_error(capsys, ["--policy", name, "--format", "c", "--out", str(tmp_path / "p.c")])
    assert f"cannot export '{name}', only trained SB3 PPO models" in err
    assert not list(tmp_path.iterdir())


def test_bad_format_and_missing_out_are_one_line_errors(tmp_path, capsys):
    err = _one_line_error(capsys, ["--policy", "pretrained", "--format", "tflite", "--out", str(tmp_path / "p")])
    assert "--format" in err and "tflite" in err and "onnx" in err
    assert "--out" in _one_line_error(capsys, ["--policy", "pretrained"])
    assert "folder" in _one_line_error(capsys, ["--policy", "pretrained", "--out", str(tmp_path)])


def test_existing_out_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "policy.onnx"
    out.write_text("keep me")
    err = _one_line_error(capsys, ["--policy", "pretrained", "--out", str(out)])
    assert "exists" in err and "--overwrite" in err and out.read_text() == "keep me"
    assert main(["export", "--policy", "pretrained", "--out", str(out), "--overwrite"]) == 0
    assert onnx.load(str(out)).graph.output[0].name == "action"
    assert [p.name for p in tmp_path.iterdir()] == ["policy.onnx"]  # no temporary file left


def test_onnx_without_the_onnx_package_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "onnx", None)  # as if not installed
    err = _one_line_error(capsys, ["--policy", "pretrained", "--out", str(tmp_path / "p.onnx")])
    assert "quadhover[export]" in err and not list(tmp_path.iterdir())


def test_help_lists_export():
    from agents.cli import build_parser

    assert "export" in build_parser().format_help()
