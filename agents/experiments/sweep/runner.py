"""``quadhover sweep``: run a spec's trials on Ray Tune, then aggregate them into one report.

Ray. Without ``--address`` (and without ``RAY_ADDRESS``) the command starts an embedded local Ray
with this machine's cores (``--cpus`` to use fewer) and shuts it down at the end; with one, it
connects to that running cluster (``ray start --head`` / ``ray start --address=HEAD:6379``) and
the same trials are spread over its nodes. Each trial asks for ``--cpus-per-trial`` CPUs (1) and
trains with one torch thread. The sweep folder must be on storage every node can write at the
same path (NFS, or one machine).

Sweep folder (``--out``):

| path | what |
|------|------|
| ``sweep.json`` | the validated spec and the sweep options: the sweep can be rerun from it |
| ``trials/<id>/`` | one finished trial (agents.experiments.sweep.trial): train/, scorecard, result.json |
| ``errors/<id>.json`` | a failed trial: its error and traceback |
| ``baselines/<name>.json`` | the baselines' scorecards on the same seeded episodes |
| ``tune-<n>/`` | Ray Tune's own experiment state of attempt n |
| ``sweep.md``, ``aggregate.*``, ``*.csv``, ``*.png`` | the aggregate (agents.experiments.sweep.report) |
| ``.quadhover.lock``, ``.quadhover-run`` | the lock of the sweep running here, the folder's marker (run_folder) |

One sweep writes a folder at a time: a sweep holds the folder's lock from start to end, and a second one
(``--resume`` of a sweep still running, or two new ones) exits 2 naming the holder, as a second ``train`` does.

Resuming (``--resume``): a grid trial whose ``trials/<id>/result.json`` exists is not run again;
failed and unfinished ones are. A search is resumed with ``Tuner.restore`` (finished trials are
kept, errored ones restarted). A trial that fails is reported in ``sweep.md`` and in the exit code
(1), and never stops the others; a sweep stopped by Ctrl-C writes the report of what is done and
exits with 130.
"""

from __future__ import annotations

import json
import math
import os
import socket
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from agents.training.atomic import atomic_write_json
from agents.training.errors import UserError
from agents.training.policies import make_policy, nominal_params
from agents.training.run_folder import RunLock, marker, write_marker

from .spec import (BEAT_OBJECTIVES, Search, SweepSpec, grid_trials, load_spec_file, parse_spec, spec_from_json)
from .trial import is_done, run_trial, score_policy

EXIT_TRIAL_FAILED = 1
"""Exit code when the sweep finished but some trial failed (reported in sweep.md)."""

EXIT_INTERRUPTED = 130
"""Exit code when the sweep was stopped (Ctrl-C) before every trial ran; the report covers those done."""


@dataclass
class SweepConfig:
    """Run a grid or an Optuna search of ``quadhover train`` trials on Ray Tune and aggregate them."""

    spec: str = ""
    """Sweep spec, YAML or JSON (see docs/sweep.md): grid or search, train, evaluation."""
    out: str = ""
    """Sweep folder (default runs/sweeps/<spec name>); one subfolder per trial."""
    resume: bool = False
    """Continue the sweep in --out: finished trials are kept, the others run (the spec is read from
    --out/sweep.json; a --spec given must be the same)."""
    address: str = ""
    """Ray cluster to run on (host:port of `ray start --head`, 'auto', or ray://host:10001); default
    RAY_ADDRESS, else an embedded local Ray started and stopped by this command."""
    cpus: int = 0
    """CPUs of the embedded local Ray (0: all of this machine's cores)."""
    cpus_per_trial: float = 1.0
    """CPUs Ray reserves for each trial."""
    max_concurrent: int = 0
    """Most trials running at once (0: as many as the CPUs allow)."""
    bootstrap: int = 2000
    """Bootstrap resamples for the aggregate's intervals."""
    seeds: tuple[int, ...] = ()
    """Grid of seeds (replaces the spec's grid.seed)."""
    scenarios: tuple[str, ...] = ()
    """Grid of training scenarios (replaces grid.scenario)."""
    algos: tuple[str, ...] = ()
    """Grid of algorithms, ppo and/or sac (replaces grid.algo)."""
    timesteps: int = 0
    """Training steps of every trial (replaces train.timesteps; 0: the spec's)."""
    trial_timeout: float = 0.0
    """Seconds a trial's training may take; a trial still training then is stopped and reported failed
    (0: no limit)."""


def build_spec(cfg: SweepConfig) -> tuple[SweepSpec, str]:
    """The spec of ``cfg`` (file plus command-line grid options) and its name; UserError if invalid."""
    try:
        data = dict(load_spec_file(cfg.spec)) if cfg.spec else {}
    except ValueError as e:
        raise UserError(str(e)) from None
    try:
        grid = dict(data.get("grid") or {})
        for key, values in (("seed", cfg.seeds), ("scenario", cfg.scenarios), ("algo", cfg.algos)):
            if values:
                grid[key] = list(values)
        if grid or "search" not in data:
            data["grid"] = grid
        if cfg.timesteps:
            data["train"] = dict(data.get("train") or {}, timesteps=cfg.timesteps)
        spec = parse_spec(data)
    except ValueError as e:
        raise UserError(f"{cfg.spec + ': ' if cfg.spec else ''}{e}") from None
    return spec, Path(cfg.spec).stem if cfg.spec else "sweep"


def check_options(cfg: SweepConfig) -> None:
    if cfg.cpus < 0:
        raise UserError(f"--cpus must be >= 0 (0: all cores), got {cfg.cpus}")
    if not cfg.cpus_per_trial > 0:
        raise UserError(f"--cpus-per-trial must be > 0, got {cfg.cpus_per_trial}")
    if cfg.max_concurrent < 0:
        raise UserError(f"--max-concurrent must be >= 0, got {cfg.max_concurrent}")
    if cfg.bootstrap < 1:
        raise UserError(f"--bootstrap must be >= 1, got {cfg.bootstrap}")
    if not (math.isfinite(cfg.trial_timeout) and cfg.trial_timeout >= 0):
        raise UserError(f"--trial-timeout must be a finite number of seconds >= 0 (0: no limit), "
                        f"got {cfg.trial_timeout}")


def resolve_address(address: str) -> str:
    """The Ray address to connect to ('' for an embedded local Ray); UserError if nothing listens there.

    ``host:port`` (the GCS of ``ray start --head``, port 6379 by default) and ``ray://host:port`` (Ray
    Client) are checked with a 3 s TCP connection, so a wrong address fails at once, not after Ray's
    own minute of retries. ``auto`` is left to Ray.
    """
    address = address or os.environ.get("RAY_ADDRESS", "")
    if not address or address in ("auto", "local"):
        return "" if address == "local" else address
    target = address.removeprefix("ray://")
    host, sep, port = target.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"--address {address!r}: expected host:port (e.g. 127.0.0.1:6379 from `ray start --head`), "
                        "ray://host:port or auto")
    try:
        with socket.create_connection((host, int(port)), timeout=3.0):
            pass
    except OSError as e:
        raise UserError(f"--address {address}: no Ray cluster reachable there ({e.strerror or e}); start one with "
                        "`ray start --head` or leave --address (and RAY_ADDRESS) unset for a local Ray") from None
    return address


def prepare_folder(cfg: SweepConfig, spec: SweepSpec | None, name: str) -> tuple[Path, SweepSpec]:
    """The sweep folder and the spec to run (the stored one when resuming)."""
    out = Path(cfg.out) if cfg.out else Path("runs") / "sweeps" / name
    stored = out / "sweep.json"
    if cfg.resume:
        if not stored.is_file():
            raise UserError(f"--resume: {stored} not found: nothing to resume in {out} (run without --resume first)")
        try:
            saved = spec_from_json(json.loads(stored.read_text())["spec"])
        except (ValueError, KeyError, TypeError) as e:
            raise UserError(f"--resume: cannot read {stored}: {e}") from None
        if spec is not None and spec.to_json() != saved.to_json():
            raise UserError(f"--resume: the spec given differs from the one in {stored}; "
                            "resume without --spec, or start a new sweep with another --out")
        return out, saved
    if stored.exists() or (out / "trials").exists():
        raise UserError(f"--out {out} already holds a sweep: continue it with --resume, or choose another --out")
    if spec is None:
        raise UserError("no sweep spec: give --spec FILE (or grid options such as --seeds)")
    return out, spec


def _started_ray(address: str, cfg: SweepConfig) -> bool:
    """Connect to or start Ray; True if this call started it (and must shut it down)."""
    import ray

    if ray.is_initialized():  # a caller's session (e.g. a test's): use it, leave it running
        return False
    if address:
        try:
            ray.init(address=address, log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as e:
            raise UserError(f"--address {address}: cannot connect to Ray: {' '.join(str(e).split())[:300]}") from None
    else:
        ray.init(num_cpus=cfg.cpus or os.cpu_count(), include_dashboard=False, log_to_driver=False)
    return True


def _trainable(trial_fn: Callable[[dict], dict], base: dict[str, Any]):
    """The Ray Tune function trainable around ``trial_fn``: one report with the trial's numbers."""
    def trainable(config: dict[str, Any]) -> None:
        from ray import tune

        trial = dict(base, **config.get("trial", {}))
        if "hp" in config:  # a search trial: its id is Tune's, its values Optuna's
            trial["trial_id"] = tune.get_context().get_trial_id()
            hp = {k: (v.item() if hasattr(v, "item") else v) for k, v in config["hp"].items()}
            trial["train"] = {**trial["train"], **hp}
            trial["varying"] = hp
        result = trial_fn(trial)
        tune.report({k: v for k, v in result.items() if isinstance(v, (int, float)) and not isinstance(v, bool)})

    return trainable


def _search_space(search: Search) -> dict[str, Any]:
    from ray import tune

    make = {"uniform": tune.uniform, "loguniform": tune.loguniform, "randint": tune.randint,
            "choice": lambda *xs: tune.choice(list(xs))}
    return {name: make[kind](*args) for name, d in search.space.items() for kind, args in d.items()}


def run_tune(out: Path, spec: SweepSpec, cfg: SweepConfig, trial_fn: Callable[[dict], dict]) -> list[dict]:
    """Run the trials still to do; returns the errors Ray Tune saw ({trial_id, error}, one per errored trial)."""
    from ray import tune

    evaluation = asdict(spec.evaluation)
    metrics = list(spec.evaluation.metrics)
    if spec.search is not None and spec.search.metric not in BEAT_OBJECTIVES:  # a scorecard objective
        metrics.append(spec.search.metric)
    base = dict(sweep_dir=str(out.resolve()), evaluation=dict(evaluation, metrics=sorted(set(metrics))),
                beat=asdict(spec.beat) if spec.beat is not None else None, timeout=cfg.trial_timeout)
    trainable = tune.with_resources(_trainable(trial_fn, base), {"cpu": cfg.cpus_per_trial})
    attempts = sorted(p for p in out.glob("tune-*") if p.is_dir())
    run_config = tune.RunConfig(name=f"tune-{len(attempts) + 1}", storage_path=str(out.resolve()), verbose=0,
                                failure_config=tune.FailureConfig(max_failures=0, fail_fast=False))
    if spec.search is None:
        todo = [t for t in grid_trials(spec) if not is_done(out, t.trial_id)]
        if not todo:
            return []
        param_space = {"trial": tune.grid_search([dict(trial_id=t.trial_id, train=t.train, varying=t.varying)
                                                  for t in todo])}
        tuner = tune.Tuner(trainable, param_space=param_space, run_config=run_config,
                           tune_config=tune.TuneConfig(max_concurrent_trials=cfg.max_concurrent or None))
    else:
        from ray.tune.search.optuna import OptunaSearch

        base["train"] = dict(spec.train)
        base["varying"] = {}
        if cfg.resume and attempts and tune.Tuner.can_restore(str(attempts[-1].resolve())):
            tuner = tune.Tuner.restore(str(attempts[-1].resolve()), trainable=trainable, resume_unfinished=True,
                                       resume_errored=False, restart_errored=True)
        else:
            searcher = OptunaSearch(metric=spec.search.metric, mode=spec.search.mode, seed=spec.search.seed)
            tuner = tune.Tuner(trainable, param_space={"hp": _search_space(spec.search)}, run_config=run_config,
                               tune_config=tune.TuneConfig(search_alg=searcher, num_samples=spec.search.num_samples,
                                                           max_concurrent_trials=cfg.max_concurrent or None))
    grid = tuner.fit()
    results = [grid[i] for i in range(len(grid))]  # a ResultGrid is indexed (its type declares no iteration)
    return [tune_error(r) for r in results if r.error is not None]


def tune_error(result) -> dict[str, str]:
    """{trial_id, error} of an errored Ray Tune result, under the id its trial used for ``errors/<id>.json``
    (so it is reported once): a grid trial's own id, a search trial's Tune id (``result.metrics["trial_id"]``,
    set by Tune even when the trial never reported), else the trial folder's name."""
    trial_id = ((result.config or {}).get("trial", {}).get("trial_id") or (result.metrics or {}).get("trial_id")
                or Path(result.path).name)
    message = str(result.error).strip().splitlines()
    return dict(trial_id=str(trial_id), error=f"{type(result.error).__name__}: {message[-1] if message else ''}")


def policy_label(varying: dict[str, Any], algo: str) -> str:
    """A trial group's name: the algorithm and the grid values other than the seed."""
    rest = {k: v for k, v in varying.items() if k not in ("seed", "algo")}
    return algo + ("" if not rest else " " + ",".join(f"{k}={v}" for k, v in rest.items()))


def collect(out: Path, spec: SweepSpec, tune_errors: list[dict]) -> tuple[dict, dict, list, list]:
    """(policy -> episode rows, policy -> runs, finished trials, errors) from the sweep folder."""
    policies: dict[str, list[dict]] = {}
    runs: dict[str, int] = {}
    trials, errors = [], []
    done = sorted(p.parent for p in (out / "trials").glob("*/result.json"))
    for d in done:
        result = json.loads((d / "result.json").read_text())
        varying = result["varying"]
        algo = varying.get("algo", spec.train.get("algo", "ppo"))
        label = result["trial_id"] if spec.search else policy_label(varying, algo)
        rows = json.loads((d / "scorecard.json").read_text())
        policies.setdefault(label, []).extend(rows)
        runs[label] = runs.get(label, 0) + 1
        trials.append(dict(result, policy=label))
    ids = {t["trial_id"] for t in trials}
    for f in sorted((out / "errors").glob("*.json")):
        e = json.loads(f.read_text())
        if e["trial_id"] not in ids:
            errors.append(dict(trial_id=e["trial_id"], error=e["error"], varying=e.get("varying", {})))
    # errors Ray Tune saw that left no error file (a worker that died, a trial function raising outside run_trial)
    errors += [e for e in tune_errors if e["trial_id"] not in ids | {x["trial_id"] for x in errors}]
    return policies, runs, trials, errors


def score_baselines(out: Path, spec: SweepSpec) -> dict[str, list[dict]]:
    """The baselines on the evaluation episodes, scored once per sweep folder (cached in baselines/)."""
    rows = {}
    for name in spec.evaluation.baselines:
        path = out / "baselines" / f"{name}.json"
        if path.is_file():
            rows[name] = json.loads(path.read_text())
            continue
        policy = make_policy(name, nominal_params(spec.evaluation.vehicle))
        rows[name] = score_policy(policy, spec.evaluation, {"trial_id": f"baseline-{name}"})
        atomic_write_json(path, rows[name])
    return rows


def run(cfg: SweepConfig, trial_fn: Callable[[dict], dict] = run_trial) -> int:
    """Run (or resume) the sweep and write its report; returns 0, or 1 if some trial failed. Raises UserError."""
    check_options(cfg)
    given = build_spec(cfg) if (cfg.spec or cfg.seeds or cfg.scenarios or cfg.algos or cfg.timesteps
                                or not cfg.resume) else None
    spec_given, name = given if given else (None, "sweep")
    out, spec = prepare_folder(cfg, spec_given, name)
    address = resolve_address(cfg.address)
    try:
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError:
        raise UserError('quadhover sweep needs Ray Tune: pip install -e ".[sweep]"') from None
    if spec.search is not None:
        try:
            import optuna  # noqa: F401
        except ImportError:
            raise UserError('a search needs optuna: pip install -e ".[sweep]"') from None
    # one sweep per folder at a time, as one writer per run folder: a second (a --resume of a sweep still
    # running) exits 2 naming the holder, before it can restart the first one's trials
    lock = RunLock(out, "sweep" + (" --resume" if cfg.resume else "")).acquire()
    try:
        out, spec = prepare_folder(cfg, spec_given, name)  # again, now that no other sweep can start here
        if marker(out) is None:
            write_marker(out, "sweep")
        return _run_locked(cfg, out, spec, address, trial_fn)
    finally:
        lock.release()


def _run_locked(cfg: SweepConfig, out: Path, spec: SweepSpec, address: str, trial_fn: Callable[[dict], dict]) -> int:
    import ray

    started = _started_ray(address, cfg)
    try:
        atomic_write_json(out / "sweep.json", dict(spec=spec.to_json(), options=asdict(cfg),
                                                   address=address or "local"))
        tune_errors = run_tune(out, spec, cfg, trial_fn)
    finally:
        if started:
            ray.shutdown()
    baselines = score_baselines(out, spec)
    policies, runs, trials, errors = collect(out, spec, tune_errors)
    for b, rows in baselines.items():
        policies[b] = rows
        runs[b] = 1
    from .report import write_report  # the report's code is needed once, at the end (not at the CLI's start)

    write_report(out, policies, runs, trials, errors, spec.evaluation, cfg.bootstrap)
    failed = {e["trial_id"] for e in errors}
    unfinished = [] if spec.search else [t.trial_id for t in grid_trials(spec)
                                         if not is_done(out, t.trial_id) and t.trial_id not in failed]
    print(f"sweep: {len(trials)} trials finished, {len(errors)} failed"
          + (f" ({', '.join(e['trial_id'] for e in errors)})" if errors else "")
          + (f", {len(unfinished)} not run (interrupted): continue with --resume --out {out}" if unfinished else "")
          + f"; wrote {out}/sweep.md", file=sys.stderr)
    if unfinished:
        return EXIT_INTERRUPTED
    return EXIT_TRIAL_FAILED if errors else 0
