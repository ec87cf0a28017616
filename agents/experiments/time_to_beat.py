"""Time to beat: train in a child process, score its checkpoints as they appear, stop at the first that beats.

The time-to-beat measurement, shared by ``benchmarks/bench_time_to_beat.py`` and the sweep's
``beat`` objective (``agents.experiments.sweep``):

* a checkpoint **beats** a reference policy (default: the paper-literal fuzzy controller) when,
  on the ``gust`` scenario's episodes seeded 0-4 (the same for both) of one vehicle (default the
  ideal one; the reference built from its parameters), it has 0 crashes and both a lower
  worst-episode gust peak deviation and a lower worst-episode altitude IAE (:func:`beats`);
* the clock starts just before ``quadhover train`` is launched, so interpreter start-up, imports
  and numba compilation count;
* every new checkpoint is scored with the trainer **suspended** (SIGSTOP ... SIGCONT): the scoring
  does not compete for the CPU and its time is subtracted from every later checkpoint's wall time.
  A checkpoint's wall time is its file's modification time minus the launch time minus the
  suspended time before it;
* the first checkpoint that beats ends the run (the trainer is killed), unless ``full``.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadhover_env import scoring
from quadhover_env.rollout import rollout

from agents.training.policies import load_sb3_policy, make_policy, nominal_params
from agents.training.run_options import read_env_options

GUST_SEEDS = tuple(range(5))
"""Episode seeds of the gust scorecard (the same for the trained policy and the reference)."""

_STEPS_RE = re.compile(r"^rl_model_(\d+)_steps\.zip$")


def gust_score(policy, vehicle: str = "ideal") -> dict[str, float]:
    """Worst gust peak deviation (m), worst IAE (m s) and crash count over the gust episodes seeded 0-4 on
    ``vehicle`` (a name of quadhover_env.VEHICLES)."""
    s = scoring.score(rollout(policy, "gust", GUST_SEEDS, vehicle=vehicle))
    peak = s["gust_peak_deviation"]
    return {"peak": float(np.nanmax(peak)) if np.isfinite(peak).any() else float("inf"),
            "iae": float(np.max(s["iae"])), "crashes": int(s["crashed"].sum())}


def beats(s: dict[str, float], ref: dict[str, float]) -> bool:
    """0 crashes, and a lower peak deviation and a lower IAE than ``ref``."""
    return s["crashes"] == 0 and s["peak"] < ref["peak"] and s["iae"] < ref["iae"]


def reference_score(name: str = "fuzzy", vehicle: str = "ideal") -> dict[str, float]:
    """:func:`gust_score` on ``vehicle`` of a built-in policy (``fuzzy``: the paper-literal fuzzy controller) built
    from that vehicle's parameters."""
    return gust_score(make_policy(name, nominal_params(vehicle)), vehicle)


@dataclass
class Checkpoint:
    steps: int
    wall: float
    """s from the launch, without the time the trainer was suspended for scoring."""
    file_time: float
    """s from the launch to the file's modification time (suspensions included)."""
    score: dict[str, float]
    beats: bool
    path: str = ""
    periods: int = 0
    """10 ms control periods of training experience: ``steps`` x the run's frame_skip."""


@dataclass
class BeatRun:
    """One watched training run: its checkpoints in order, scored."""

    seed: int
    command: list[str]
    checkpoints: list[Checkpoint] = field(default_factory=list)
    load_start: float = 0.0
    load_end: float = 0.0
    returncode: int | None = None
    stderr: str = ""
    frame_skip: int = 1
    """The run's frame_skip (from its config.json): each policy step is that many 10 ms periods."""

    @property
    def first_beat(self) -> Checkpoint | None:
        return next((c for c in self.checkpoints if c.beats), None)

    @property
    def throughput(self) -> float:
        """env-steps/s between the first and the last checkpoint (nan with fewer than 2)."""
        c = self.checkpoints
        if len(c) < 2 or c[-1].wall <= c[0].wall:
            return float("nan")
        return (c[-1].steps - c[0].steps) / (c[-1].wall - c[0].wall)

    @property
    def startup(self) -> float:
        """Launch to the first checkpoint, minus collecting its steps at :attr:`throughput`, s."""
        if not self.checkpoints or not np.isfinite(self.throughput):
            return float("nan")
        return self.checkpoints[0].wall - self.checkpoints[0].steps / self.throughput


def _new_checkpoints(ckdir: Path, seen: set[int]) -> list[tuple[int, Path]]:
    """Complete checkpoints (model and normaliser written) not scored yet, oldest first."""
    found = []
    for p in ckdir.glob("rl_model_*_steps.zip") if ckdir.is_dir() else ():
        m = _STEPS_RE.match(p.name)
        if m and int(m[1]) not in seen and (ckdir / f"rl_model_vecnormalize_{m[1]}_steps.pkl").is_file():
            found.append((int(m[1]), p))
    return sorted(found)


def watch_training(command: Sequence[str], checkpoint_dir: Path, ref: dict[str, float], seed: int = 0,
                   full: bool = False, env: dict[str, str] | None = None, log: Callable[[str], None] = print,
                   score: Callable[[Path], dict[str, float]] | None = None, stderr_path: Path | None = None,
                   preexec_fn=None, timeout: float | None = None, vehicle: str = "ideal") -> BeatRun:
    """Launch ``command`` (a ``quadhover train`` writing checkpoints to ``checkpoint_dir``) and score
    each checkpoint as it appears with the trainer suspended; stop at the first that beats ``ref``.

    ``score(path)`` scores a checkpoint (default: :func:`gust_score` of the loaded model on ``vehicle``). The
    trainer is never left behind: on any exception (SIGTERM included, if it raises) it is killed.
    With ``timeout`` (s), TimeoutError once the run has taken that long (the trainer killed).
    """
    if score is None:
        def score(path: Path) -> dict[str, float]:
            return gust_score(load_sb3_policy(path), vehicle)

    command = list(command)
    result = BeatRun(seed, command, load_start=os.getloadavg()[0])
    seen: set[int] = set()
    suspended: list[tuple[float, float]] = []  # (from, to) wall-clock intervals the trainer was stopped
    errfile = open(stderr_path, "w+b") if stderr_path else _temp_binary()
    t0 = time.time()
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=errfile, preexec_fn=preexec_fn)
    try:
        done = False
        while not done:
            if timeout and time.time() - t0 > timeout:
                raise TimeoutError(f"stopped after the time limit of {timeout:g} s (quadhover train still running)")
            running = proc.poll() is None
            new = _new_checkpoints(checkpoint_dir, seen)
            if not new and not running:
                break
            if not new:
                time.sleep(0.05)
                continue
            if running:
                proc.send_signal(signal.SIGSTOP)
                _wait_until_stopped(proc.pid)
            stop_at = time.time()  # the trainer is stopped: every file it wrote is older than this
            try:
                if not result.checkpoints:
                    options = read_env_options(checkpoint_dir)
                    result.frame_skip = options.frame_skip if options is not None else 1
                for steps, path in new:
                    seen.add(steps)
                    mtime = path.stat().st_mtime
                    wall = mtime - t0 - sum(b - a for a, b in suspended if b <= mtime)
                    s = score(path)
                    c = Checkpoint(steps, wall, mtime - t0, s, beats(s, ref), str(path), steps * result.frame_skip)
                    result.checkpoints.append(c)
                    log(f"  seed {seed}: {steps:>8,} steps {wall:6.1f} s  crashes {s['crashes']} "
                        f"peak {s['peak']:.3f} IAE {s['iae']:.3f}{'  BEATS' if c.beats else ''}")
                    if c.beats and not full:
                        done = True
                        break
            finally:
                if running:
                    proc.send_signal(signal.SIGCONT)
                suspended.append((stop_at, time.time()))
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGCONT)
            proc.kill()
        result.returncode = proc.wait()
        errfile.seek(0)
        result.stderr = errfile.read().decode(errors="replace")[-4000:]
        errfile.close()
        result.load_end = os.getloadavg()[0]
    if proc.returncode not in (0, -signal.SIGKILL):
        log(f"  seed {seed}: quadhover train exited {proc.returncode}: {result.stderr[-2000:]}")
    return result


def _wait_until_stopped(pid: int, limit: float = 2.0) -> None:
    """Return once process ``pid`` is stopped (``T`` in /proc/<pid>/stat), at most ``limit`` s: a signal
    takes effect some time after it is sent (long on a loaded machine), and the clock must not count
    the trainer's last writes as suspended time. Without /proc, after ``limit`` / 40 s."""
    stat = Path(f"/proc/{pid}/stat")
    end = time.time() + limit
    while time.time() < end:
        try:
            state = stat.read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            time.sleep(limit / 40)
            return
        if state in ("T", "t", "Z", "X"):
            return
        time.sleep(0.001)


def _temp_binary():
    return tempfile.TemporaryFile()
