"""The shipped pretrained PPO policy: present, small, documented, and it flies."""

from __future__ import annotations

import hashlib
import json
import shlex

import pytest

from agents.training.errors import UserError
from agents.training.policies import PRETRAINED_DIR, PRETRAINED_MODEL, load_sb3_policy, make_policy
from quadhover_env.rollout import rollout
from quadhover_env.scoring import score


def _flags(command: str) -> dict[str, str]:
    """The ``--name value`` pairs of a command line (bare ``--x`` / ``--no-x`` flags left out)."""
    words = shlex.split(command)[2:]
    out, i = {}, 0
    while i < len(words):
        if i + 1 < len(words) and not words[i + 1].startswith("--"):
            out[words[i][2:]], i = words[i + 1], i + 2
        else:
            i += 1
    return out


def test_shipped_files_are_small_and_have_provenance():
    total = sum(p.stat().st_size for p in PRETRAINED_DIR.iterdir())
    assert total < 2 * 1024 * 1024
    prov = json.loads((PRETRAINED_DIR / "PROVENANCE.json").read_text())
    assert prov["command"].startswith("quadhover train --algo ppo")
    assert {"torch", "stable_baselines3", "gymnasium", "numpy"} <= set(prov["library_versions"])
    for name, digest in prov["sha256"].items():  # the provenance describes the very files shipped
        assert hashlib.sha256((PRETRAINED_DIR / name).read_bytes()).hexdigest() == digest, name
    assert set(prov["sha256"]) <= {p.name for p in PRETRAINED_DIR.iterdir()}
    assert f"--seed {prov['seed']}" in prov["command"] and f"--out {prov['config']['out']}" in prov["command"]
    for folder in (PRETRAINED_DIR, PRETRAINED_DIR / "robust", PRETRAINED_DIR / "crazyflie"):
        path = folder / "PROVENANCE.json"
        shipped = json.loads(path.read_text())  # the recorded command says what its recorded config holds
        given = _flags(shipped["command"])
        legacy = {"frame_skip": 1, "reward_weights": "", "deterministic_action": "mean"}  # absent then: their values
        for flag, value in given.items():
            key = flag.replace("-", "_")
            assert str(shipped["config"].get(key, legacy.get(key))) == value, (path, flag)
        if folder == PRETRAINED_DIR:  # trained on an earlier CLI, whose flags it records
            assert given["deterministic-action"] == "mean" and shipped["cli_commit"] == "9ab6976"
    from stable_baselines3 import PPO

    assert PPO.load(PRETRAINED_MODEL, device="cpu").num_timesteps == prov["timesteps"]


def test_pretrained_beats_the_paper_fuzzy_controller_on_the_gust():
    ppo = score(rollout(make_policy("pretrained"), "gust", [0, 1]))
    fuzzy = score(rollout(make_policy("fuzzy"), "gust", [0, 1]))
    assert ppo["crashed"].sum() == 0
    assert (ppo["gust_peak_deviation"] < fuzzy["gust_peak_deviation"]).all()
    assert (ppo["iae"] < fuzzy["iae"]).all()


@pytest.mark.parametrize("scenario", ["turbulence", "tilted", "cosine_gust"])
def test_pretrained_does_not_crash(scenario):
    assert score(rollout(make_policy("pretrained"), scenario, [0, 1, 2]))["crashed"].sum() == 0


def test_a_model_without_its_normaliser_is_refused(tmp_path):
    lone = tmp_path / "model.zip"
    lone.write_bytes(PRETRAINED_MODEL.read_bytes())
    with pytest.raises(UserError, match="normaliser not found"):
        load_sb3_policy(lone)
