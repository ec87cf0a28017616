"""Wall time from scratch to the first PPO checkpoint that beats the paper-literal fuzzy controller on `gust`.

    python benchmarks/bench_time_to_beat.py --seeds 0,1,2,3,4                 # the shipped defaults
    python benchmarks/bench_time_to_beat.py --seeds 0,1 -- --n-epochs 5      # extra `quadhover train` options
    python benchmarks/bench_time_to_beat.py --seeds 0 --cold                 # on an empty numba cache

For each seed, ``quadhover train --seed S --checkpoint-freq K --eval-freq 0 --timesteps BUDGET``
(plus any options after ``--``) is launched as a subprocess; the clock starts just before the
launch, so interpreter start-up, imports and numba compilation (or cache loading) count. While it
trains, every new checkpoint is scored on the `gust` scenario (seeds 0-4, the same episodes the
fuzzy controller flies) with the training process *suspended* (SIGSTOP .. SIGCONT): the time spent
scoring is subtracted from the wall time of every later checkpoint, so scoring is not on the clock
and does not compete for the CPU. A checkpoint's wall time is its file's modification time minus
the launch time minus the suspended time before it.

A checkpoint *beats* the fuzzy controller when it has 0 crashes and both a lower gust peak
deviation and a lower altitude IAE (worst over the 5 episodes, for both policies). The first one
that beats it ends the run (the trainer is killed), unless ``--full`` (train the whole budget and
score every checkpoint: the sample-efficiency curve, ``benchmarks/sample_efficiency.py``).

Reported per seed: steps and wall time to beat, training throughput (env-steps/s between the first
and the last checkpoint, so start-up is excluded) and the start-up time (launch to the first
checkpoint minus the time to collect it at that throughput); then the median and max over seeds,
and the machine's load average (``os.getloadavg``) at the start and end of each run, because wall
times on a shared machine are inflated by the other processes.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

GUST_SEEDS = list(range(5))
"""Episode seeds of the gust scorecard (the same for PPO and the fuzzy controller)."""
_STEPS_RE = re.compile(r"^rl_model_(\d+)_steps\.zip$")


def gust_score(policy) -> dict[str, float]:
    """Worst gust peak deviation (m), worst IAE (m s) and crash count over the 5 gust episodes."""
    from quadhover_env.rollout import rollout
    from quadhover_env.scoring import score

    s = score(rollout(policy, "gust", GUST_SEEDS))
    peak = s["gust_peak_deviation"]
    return {"peak": float(np.nanmax(peak)) if np.isfinite(peak).any() else float("inf"),
            "iae": float(np.max(s["iae"])), "crashes": int(s["crashed"].sum())}


def beats(s: dict[str, float], ref: dict[str, float]) -> bool:
    """0 crashes, lower peak deviation and lower IAE than ``ref``."""
    return s["crashes"] == 0 and s["peak"] < ref["peak"] and s["iae"] < ref["iae"]


def fuzzy_reference() -> dict[str, float]:
    from agents.policies import make_policy

    return gust_score(make_policy("fuzzy"))


@dataclass
class Checkpoint:
    steps: int
    wall: float
    """s from the launch, without the time the trainer was suspended for scoring."""
    file_time: float
    """s from the launch to the file's modification time (suspensions included)."""
    score: dict[str, float]
    beats: bool


@dataclass
class SeedResult:
    seed: int
    command: list[str]
    checkpoints: list[Checkpoint] = field(default_factory=list)
    load_start: float = 0.0
    load_end: float = 0.0
    returncode: int | None = None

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


def train_command(seed: int, out: Path, timesteps: int, checkpoint_every: int, extra: list[str]) -> list[str]:
    exe = shutil.which("quadhover")
    head = [exe] if exe else [sys.executable, "-m", "agents.cli"]
    return [*head, "train", "--seed", str(seed), "--out", str(out), "--timesteps", str(timesteps),
            "--checkpoint-freq", str(checkpoint_every), "--eval-freq", "0", "--verbose", "0",
            "--no-progress-bar", *extra]


def run_seed(seed: int, timesteps: int, checkpoint_every: int, extra: list[str], ref: dict[str, float],
             full: bool = False, env: dict[str, str] | None = None, log=print) -> SeedResult:
    """Train one seed in a subprocess, scoring checkpoints as they appear with the trainer suspended."""
    from agents.policies import load_sb3_policy

    with tempfile.TemporaryDirectory(prefix="ttb_") as tmp:
        out = Path(tmp) / "run"
        cmd = train_command(seed, out, timesteps, checkpoint_every, extra)
        result = SeedResult(seed, cmd, load_start=os.getloadavg()[0])
        ckdir = out / "checkpoints"
        seen: set[int] = set()
        suspended: list[tuple[float, float]] = []  # (from, to) wall-clock intervals the trainer was stopped
        t0 = time.time()
        errfile = open(Path(tmp) / "stderr.txt", "w+b")
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=errfile)

        def pending() -> list[tuple[int, Path]]:
            found = []
            for p in ckdir.glob("rl_model_*_steps.zip") if ckdir.is_dir() else ():
                m = _STEPS_RE.match(p.name)
                if m and int(m[1]) not in seen and (ckdir / f"rl_model_vecnormalize_{m[1]}_steps.pkl").is_file():
                    found.append((int(m[1]), p))
            return sorted(found)

        try:
            done = False
            while not done:
                running = proc.poll() is None
                new = pending()
                if not new and not running:
                    break
                if not new:
                    time.sleep(0.05)
                    continue
                stop_at = time.time()
                if running:
                    proc.send_signal(signal.SIGSTOP)
                try:
                    for steps, path in new:
                        seen.add(steps)
                        mtime = path.stat().st_mtime
                        wall = mtime - t0 - sum(b - a for a, b in suspended if b <= mtime)
                        s = gust_score(load_sb3_policy(path))
                        c = Checkpoint(steps, wall, mtime - t0, s, beats(s, ref))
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
        finally:  # also on an exception or SIGTERM: never leave the trainer behind
            if proc.poll() is None:
                proc.send_signal(signal.SIGCONT)
                proc.kill()
        result.returncode = proc.wait()
        errfile.seek(0)
        err = errfile.read().decode(errors="replace")
        errfile.close()
        if proc.returncode not in (0, -signal.SIGKILL):
            log(f"  seed {seed}: quadhover train exited {proc.returncode}: {err[-2000:]}")
        result.load_end = os.getloadavg()[0]
    return result


def run_seeds(fn, seeds: list[int], jobs: int = 1) -> list:
    """``[fn(seed) for seed in seeds]``, ``jobs`` at a time (threads: each waits on its own trainer)."""
    if jobs <= 1:
        return [fn(s) for s in seeds]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(jobs) as pool:
        return list(pool.map(fn, seeds))


def summarize(results: list[SeedResult], timesteps: int) -> dict:
    beat = [r.first_beat for r in results]
    walls = [b.wall if b else float("inf") for b in beat]
    steps = [b.steps if b else float("inf") for b in beat]
    return {"median_s": statistics.median(walls), "max_s": max(walls),
            "median_steps": statistics.median(steps), "max_steps": max(steps),
            "median_throughput": float(np.nanmedian([r.throughput for r in results])),
            "median_startup_s": float(np.nanmedian([r.startup for r in results])),
            "all_beat": all(beat), "budget": timesteps}


def print_table(results: list[SeedResult], ref: dict[str, float], timesteps: int) -> None:
    print(f"fuzzy (paper) on gust: peak deviation {ref['peak']:.3f} m, IAE {ref['iae']:.3f} m.s")
    print("| seed | steps to beat | s to beat | env-steps/s | start-up, s | load avg (start, end) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for r in results:
        b = r.first_beat
        st = f"{b.steps:,}" if b else f"> {timesteps:,}"
        wt = f"{b.wall:.1f}" if b else "never"
        print(f"| {r.seed} | {st} | {wt} | {r.throughput:,.0f} | {r.startup:.1f} | "
              f"{r.load_start:.1f}, {r.load_end:.1f} |")
    s = summarize(results, timesteps)
    print(f"median {s['median_s']:.1f} s ({s['median_steps']:,.0f} steps), max {s['max_s']:.1f} s "
          f"({s['max_steps']:,.0f} steps); median throughput {s['median_throughput']:,.0f} env-steps/s, "
          f"start-up {s['median_startup_s']:.1f} s")


def _exit_on_sigterm() -> None:
    """SIGTERM raises SystemExit, so the ``finally`` of :func:`run_seed` kills the trainer."""
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))


def split_train_options(argv: list[str]) -> tuple[list[str], list[str]]:
    """``[own options] -- [quadhover train options]`` -> (own, train)."""
    if "--" not in argv:
        return list(argv), []
    i = argv.index("--")
    return argv[:i], argv[i + 1:]


def main(argv: list[str] | None = None) -> None:
    _exit_on_sigterm()
    argv, extra = split_train_options(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated training seeds")
    parser.add_argument("--timesteps", type=int, default=400_000, help="budget per seed (env steps)")
    parser.add_argument("--checkpoint-every", type=int, default=10_000, help="env steps between checkpoints")
    parser.add_argument("--full", action="store_true", help="train the whole budget, score every checkpoint")
    parser.add_argument("--cold", action="store_true",
                        help="each seed on an empty numba cache (NUMBA_CACHE_DIR in a fresh temp dir)")
    parser.add_argument("--json", default="", help="also write the per-seed results to this JSON file")
    parser.add_argument("--jobs", type=int, default=1,
                        help="seeds trained at once (default 1: on an idle machine, the measurement; more only "
                             "for samples-to-beat, since parallel seeds slow each other's wall clock)")
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]

    ref = fuzzy_reference()
    def one(seed: int) -> SeedResult:
        if not args.cold:
            return run_seed(seed, args.timesteps, args.checkpoint_every, extra, ref, args.full)
        cache = tempfile.mkdtemp(prefix="ttb_numba_")
        try:
            return run_seed(seed, args.timesteps, args.checkpoint_every, extra, ref, args.full,
                            dict(os.environ, NUMBA_CACHE_DIR=cache))
        finally:
            shutil.rmtree(cache, ignore_errors=True)

    results = run_seeds(one, seeds, args.jobs)
    print(f"command: {' '.join(results[0].command)}  (per seed; --cold: {args.cold})")
    print_table(results, ref, args.timesteps)
    if args.json:
        Path(args.json).write_text(json.dumps({"fuzzy": ref, "extra": extra, "cold": args.cold,
                                               "summary": summarize(results, args.timesteps),
                                               "seeds": [asdict(r) for r in results]}, indent=1))


if __name__ == "__main__":
    main()
