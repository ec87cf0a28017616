"""Time to floor: train seeds one at a time, then score every checkpoint against issue #19's floors.

    python benchmarks/time_to_floor.py --seeds 0,1,2,3,4 --out runs/ttf -- \\
        --scenario all --vehicle realistic --randomize realistic --error-integral ...

Everything after ``--`` goes to ``quadhover train`` (with ``--seed S --checkpoint-freq F --out OUT/seed_S``
added). Per seed:

1. the training runs alone, in a child process (the seeds one after the other, nothing else running); the
   clock starts just before it is launched, so interpreter start-up, imports and numba compilation count;
2. once every seed has trained, every checkpoint and final model is scored (``--jobs`` seeds at a time):
   one ``quadhover robustness --vehicle V --policies <checkpoints> pid`` run on the default grid, and
   the steady hover offset (``benchmarks/hover_offset.py``: mean |altitude error| over the last 5 s of
   ``hover``, 20 episodes, nominal vehicle);
3. a checkpoint's time is its file's modification time minus the launch time.

A checkpoint meets the **crash floors** with 0 crashes on hover, gust and tilted in every row and no more
turbulence crashes than PID in any; it meets **all floors** with, besides, the gust IAE and effort floors of
``benchmarks/robust_floors.py --versus pid`` and a hover offset of at most ``--offset`` (1 cm). Prints a
Markdown table per seed and the time to each floor (median and range over the seeds).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_cold_start import cpu_model  # noqa: E402
from robust_floors import load, pid_floors  # noqa: E402

_STEPS = re.compile(r"^rl_model_(\d+)_steps\.zip$")


def train(seed: int, out: Path, train_args: list[str], checkpoint_freq: int) -> tuple[float, float]:
    """Run ``quadhover train`` for one seed; returns (launch time, process wall time), s."""
    cmd = ["quadhover", "train", *train_args, "--seed", str(seed), "--checkpoint-freq", str(checkpoint_freq),
           "--out", str(out), "--no-progress-bar"]
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))
    log = open(out.with_suffix(".log"), "w")
    start = time.time()
    proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, check=False)
    wall = time.time() - start
    if proc.returncode != 0:
        raise SystemExit(f"time_to_floor: seed {seed}: quadhover train exited {proc.returncode} (see {log.name})")
    return start, wall


def checkpoints(run: Path, start: float) -> list[tuple[int, float, Path]]:
    """(steps, s from launch, path) of every checkpoint and of the final model, in order of steps."""
    found = []
    for p in (run / "checkpoints").glob("rl_model_*_steps.zip"):
        m = _STEPS.match(p.name)
        if m:
            found.append((int(m[1]), p.stat().st_mtime - start, p))
    config = json.loads((run / "config.json").read_text())
    final = run / "model.zip"
    steps = int(config.get("timesteps", 0))
    if final.is_file() and all(s != steps for s, _, _ in found):
        found.append((steps, final.stat().st_mtime - start, final))
    return sorted(found)


def score(run: Path, models: list[Path], vehicle: str, offset_episodes: int) -> subprocess.Popen:
    """Start scoring ``models`` (a child process): their robustness CSV with PID's (``run/robustness``), then
    each one's mean hover offset, m (``run/offsets.json``, by ``benchmarks/hover_offset.py``)."""
    names = " ".join(map(str, models))
    robustness = f"quadhover robustness --vehicle {vehicle} --policies {names} pid --out {run / 'robustness'} " \
                 "--no-plots --overwrite"
    offsets = f"{sys.executable} {HERE / 'hover_offset.py'} {names} --vehicle {vehicle} --episodes " \
              f"{offset_episodes} --json {run / 'offsets.json'}"
    log = open(run / "robustness.log", "w")
    return subprocess.Popen(["bash", "-c", f"{robustness} && {offsets}"], stdout=log, stderr=subprocess.STDOUT)


def main() -> None:
    argv = sys.argv[1:]
    split = argv.index("--") if "--" in argv else len(argv)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--out", required=True, help="a new folder: one run per seed")
    ap.add_argument("--checkpoint-freq", type=int, default=250_000, help="policy steps between checkpoints")
    ap.add_argument("--vehicle", default="realistic", help="the grid's base vehicle")
    ap.add_argument("--offset", type=float, default=0.01, help="the hover-offset floor, m")
    ap.add_argument("--offset-episodes", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2, help="seeds scored at once, after all have trained")
    args = ap.parse_args(argv[:split])
    train_args = argv[split + 1:]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=False)
    (out / "command.txt").write_text(" ".join(["quadhover", "train", *train_args]) + "\n")
    print(f"train: quadhover train {' '.join(train_args)}\nCPU: {cpu_model()}, load {os.getloadavg()[0]:.2f}\n")
    first = {"crash floors": [], "all floors": []}
    seeds = [int(x) for x in args.seeds.split(",")]
    trained = {}
    for seed in seeds:  # one training at a time, nothing else running
        run = out / f"seed_{seed}"
        start, wall = train(seed, run, train_args, args.checkpoint_freq)
        trained[seed] = (run, wall, checkpoints(run, start))
        print(f"seed {seed}: trained in {wall:.0f} s (process)", flush=True)
    pending = list(seeds)
    running: list[tuple[int, subprocess.Popen]] = []
    while pending or running:
        while pending and len(running) < args.jobs:
            seed = pending.pop(0)
            run, _, found = trained[seed]
            running.append((seed, score(run, [p for _, _, p in found], args.vehicle, args.offset_episodes)))
        seed, proc = running.pop(0)
        if proc.wait() != 0:
            raise SystemExit(f"time_to_floor: scoring seed {seed} failed (see {trained[seed][0] / 'robustness.log'})")
    print()
    for seed in seeds:
        run, wall, found = trained[seed]
        data, order = load(run / "robustness" / "robustness.csv")
        offsets = json.loads((run / "offsets.json").read_text())
        print(f"### seed {seed} (training process {wall:.0f} s)\n")
        print("| steps | s from launch | crashes hover+gust+tilted / turbulence (PID) | gust IAE <= PID | "
              "worst IAE / PID | hover offset (cm) | floors missed |")
        print("|---:|---:|---|---:|---:|---:|---|")
        hit = {"crash floors": None, "all floors": None}
        for steps, t, path in found:
            f = pid_floors(data, order, str(path))
            crash_ok = not any(x in ("crashes", "turbulence crashes > PID") for _, ms in f.misses for x in ms)
            offset = offsets[str(path)]
            misses = [f"{p}: {', '.join(m)}" for p, m in f.misses]
            if not offset <= args.offset:
                misses.append(f"hover offset {100 * offset:.2f} cm")
            for key, ok in (("crash floors", crash_ok), ("all floors", not misses)):
                if ok and hit[key] is None:
                    hit[key] = t
            t_ = f.totals
            print(f"| {steps:,} | {t:.0f} | {t_['hover'] + t_['gust'] + t_['tilted']} / {t_['turbulence']} "
                  f"({t_['pid_turbulence']}) | {100 * f.share:.0f} % | {f.ratios.max():.2f} | {100 * offset:.2f} | "
                  f"{'; '.join(misses) or 'none'} |")
        print()
        for key in first:
            first[key].append(hit[key])
    print("| floor | seeds that reach it | s from launch: median | range |")
    print("|---|---:|---:|---|")
    for key, times in first.items():
        reached = [t for t in times if t is not None]
        med = f"{statistics.median(reached):.0f}" if reached else "-"
        rng = f"{min(reached):.0f}-{max(reached):.0f}" if reached else "-"
        print(f"| {key} | {len(reached)} of {len(times)} | {med} | {rng} |")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
