"""Check the robust policy's floors (issue: policies that survive a real vehicle) on a `quadhover robustness` CSV.

    quadhover robustness --policies pretrained-robust pid fuzzy --out runs/rob
    python benchmarks/robust_floors.py runs/rob/robustness.csv --policy pretrained-robust

Per perturbation row of the grid: crashes on hover, gust and tilted (floor 0); turbulence crashes
vs PID's (floor: no more); gust peak deviation and altitude IAE (median) vs the paper-literal
fuzzy controller (floor: lower); rotor effort and action smoothness (median) vs PID's under the
sensor noise rows (floor: within 3x). Prints one line per row and the rows that miss a floor.

``--versus pid`` checks issue #19's floors instead (gust IAE and effort against PID; see :func:`versus_pid`):

    python benchmarks/robust_floors.py runs/rob/robustness.csv --policy model --versus pid

A crashed episode's IAE covers only the time it flew (the scorecard's rule), so, as the README
reads the tables, a row where the fuzzy controller crashed is read as "crashed": there the policy
beats it if it crashed in fewer of the row's gust episodes, whatever the truncated IAE (the row is
marked "fuzzy crashed k/20"). Elsewhere the medians are compared.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np


def load(path):
    data = defaultdict(lambda: defaultdict(list))  # (perturbation, scenario, policy) -> metric -> values
    order = []
    for row in csv.DictReader(open(path)):
        key = (row["perturbation"], row["scenario"], row["policy"])
        if row["perturbation"] not in order:
            order.append(row["perturbation"])
        for k, v in row.items():
            if k not in ("perturbation", "family", "scenario", "policy", "termination"):
                data[key][k].append(float(v) if v not in ("", "nan") else np.nan)
    return data, order


def versus_fuzzy(args) -> None:
    data, order = load(args.csv)
    med = lambda key, m: float(np.nanmedian(data[key][m])) if data[key][m] else np.nan  # noqa: E731
    crashes = lambda key: int(np.nansum(data[key]["crashed"]))  # noqa: E731
    misses = []
    print("| perturbation | crashes hover/gust/tilted/turb (PID turb) | gust peak vs fuzzy | gust IAE vs fuzzy "
          "| effort / PID | smoothness / PID |")
    print("|---|---|---|---|---:|---:|")
    for pert in order:
        r = {s: (pert, s, args.policy) for s in ("hover", "gust", "tilted", "turbulence")}
        c = {s: crashes(k) for s, k in r.items()}
        pid_turb = crashes((pert, "turbulence", args.pid))
        peak, peak_f = med(r["gust"], "gust_peak_deviation"), med((pert, "gust", args.fuzzy), "gust_peak_deviation")
        iae, iae_f = med(r["gust"], "iae"), med((pert, "gust", args.fuzzy), "iae")
        fuzzy_crashed = crashes((pert, "gust", args.fuzzy)) if data[(pert, "gust", args.fuzzy)]["crashed"] else 0
        survives_more = fuzzy_crashed > c["gust"]
        eff = med(r["hover"], "control_effort") / med((pert, "hover", args.pid), "control_effort")
        smo = med(r["hover"], "action_smoothness") / med((pert, "hover", args.pid), "action_smoothness")
        row_miss = []
        if c["hover"] or c["gust"] or c["tilted"]:
            row_miss.append("crashes")
        if c["turbulence"] > pid_turb:
            row_miss.append("turbulence crashes > PID")
        if np.isfinite(peak_f) and not (peak < peak_f or survives_more):  # n/a where the row has no gust episodes
            row_miss.append("gust peak")
        if np.isfinite(iae_f) and not (iae < iae_f or survives_more):
            row_miss.append("gust IAE")
        if pert.startswith("noise") or pert == "vehicle=realistic":
            if eff > 3:
                row_miss.append("effort > 3x PID")
            if smo > 3:
                row_miss.append("smoothness > 3x PID")
        if row_miss:
            misses.append((pert, row_miss))
        n_fuzzy = len(data[(pert, "gust", args.fuzzy)]["crashed"])
        note = f" (fuzzy crashed {fuzzy_crashed}/{n_fuzzy})" if fuzzy_crashed else ""
        print(f"| `{pert}` | {c['hover']}/{c['gust']}/{c['tilted']}/{c['turbulence']} ({pid_turb}) "
              f"| {peak:.3f} vs {peak_f:.3f}{note} | {iae:.3f} vs {iae_f:.3f}{note} | {eff:.2f} | {smo:.2f} |")
    print()
    print("misses:", "none" if not misses else "; ".join(f"{p}: {', '.join(m)}" for p, m in misses))


@dataclass
class PidFloors:
    """Issue #19's floors of one policy on one grid, against PID (:func:`pid_floors`)."""

    rows: list[tuple[str, dict[str, int], int, float, float, float]] = field(default_factory=list)
    """Per perturbation: (name, crashes per scenario, PID's turbulence crashes, gust IAE / PID, effort / PID,
    smoothness / PID)."""
    totals: dict[str, int] = field(default_factory=dict)
    ratios: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Gust IAE / PID's on the rows with gust episodes."""
    effort: list[float] = field(default_factory=list)
    smooth: list[float] = field(default_factory=list)
    misses: list[tuple[str, list[str]]] = field(default_factory=list)

    @property
    def share(self) -> float:
        """Share of the rows whose gust IAE is at most PID's."""
        return float(np.mean(self.ratios <= 1.0)) if len(self.ratios) else float("nan")

    @property
    def met(self) -> bool:
        return not self.misses


def pid_floors(data, order, policy: str, pid: str = "pid", iae_share: float = 0.8, iae_cap: float = 1.25,
               effort_limit: float = 2.0, noise_rows=("nominal", "noise", "vehicle=realistic")) -> PidFloors:
    """Issue #19's floors, against PID: 0 crashes on hover/gust/tilted in every row, turbulence crashes <= PID's;
    gust IAE (median) <= PID's on >= ``iae_share`` of the rows and <= ``iae_cap`` x PID's on every row; rotor
    effort and action smoothness (median, hover) within ``effort_limit`` x PID's on the rows with the realistic
    noise (``noise_rows``, prefixes). ``data``, ``order``: :func:`load` of a robustness CSV."""
    med = lambda key, m: float(np.nanmedian(data[key][m])) if data[key][m] else np.nan  # noqa: E731
    crashes = lambda key: int(np.nansum(data[key]["crashed"]))  # noqa: E731
    out = PidFloors(totals=defaultdict(int))
    ratios = []
    for pert in order:
        r = {s: (pert, s, policy) for s in ("hover", "gust", "tilted", "turbulence")}
        c = {s: crashes(k) for s, k in r.items()}
        for s, n in c.items():
            out.totals[s] += n
        pid_turb = crashes((pert, "turbulence", pid))
        out.totals["pid_turbulence"] += pid_turb
        ratio = med(r["gust"], "iae") / med((pert, "gust", pid), "iae")
        eff = med(r["hover"], "control_effort") / med((pert, "hover", pid), "control_effort")
        smo = med(r["hover"], "action_smoothness") / med((pert, "hover", pid), "action_smoothness")
        if np.isfinite(ratio):  # a row without gust episodes (dryden=...) has no ratio
            ratios.append(ratio)
        row_miss = []
        if c["hover"] or c["gust"] or c["tilted"]:
            row_miss.append("crashes")
        if c["turbulence"] > pid_turb:
            row_miss.append("turbulence crashes > PID")
        if ratio > iae_cap:
            row_miss.append(f"gust IAE > {iae_cap}x PID")
        if any(pert.startswith(p) for p in noise_rows) and np.isfinite(eff):
            out.effort.append(eff)
            out.smooth.append(smo)
            if eff > effort_limit:
                row_miss.append(f"effort > {effort_limit}x PID")
            if smo > effort_limit:
                row_miss.append(f"smoothness > {effort_limit}x PID")
        if row_miss:
            out.misses.append((pert, row_miss))
        out.rows.append((pert, c, pid_turb, ratio, eff, smo))
    out.ratios = np.array(ratios)
    if out.share < iae_share:
        out.misses.append(("grid", [f"gust IAE <= PID on only {100 * out.share:.0f} % of rows"]))
    return out


def versus_pid(args) -> None:
    """Print :func:`pid_floors` row by row, then the totals and the misses."""
    data, order = load(args.csv)
    f = pid_floors(data, order, args.policy, args.pid, args.iae_share, args.iae_cap, args.effort_limit,
                   args.noise_rows)
    print("| perturbation | crashes hover/gust/tilted/turb (PID turb) | gust IAE / PID | effort / PID "
          "| smoothness / PID |")
    print("|---|---|---:|---:|---:|")
    for pert, c, pid_turb, ratio, eff, smo in f.rows:
        print(f"| `{pert}` | {c['hover']}/{c['gust']}/{c['tilted']}/{c['turbulence']} ({pid_turb}) | {ratio:.2f} "
              f"| {eff:.2f} | {smo:.2f} |")
    ratios, t = f.ratios, f.totals
    print()
    print(f"crashes: hover {t['hover']}, gust {t['gust']}, tilted {t['tilted']}, turbulence "
          f"{t['turbulence']} (PID {t['pid_turbulence']})")
    print(f"gust IAE <= PID on {int((ratios <= 1.0).sum())}/{len(ratios)} rows ({100 * f.share:.0f} %; floor "
          f"{100 * args.iae_share:.0f} %), > {args.iae_cap}x on {int((ratios > args.iae_cap).sum())}; "
          f"worst {ratios.max():.2f}x, median {np.median(ratios):.2f}x")
    if f.effort:
        print(f"noise rows ({', '.join(args.noise_rows)}): effort / PID worst {max(f.effort):.2f}, "
              f"smoothness / PID worst {max(f.smooth):.2f} (floor {args.effort_limit})")
    print("misses:", "none" if f.met else "; ".join(f"{p}: {', '.join(m)}" for p, m in f.misses))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--policy", required=True, help="the robust policy's name in the CSV")
    ap.add_argument("--pid", default="pid")
    ap.add_argument("--fuzzy", default="fuzzy")
    ap.add_argument("--versus", choices=("fuzzy", "pid"), default="fuzzy",
                    help="fuzzy: the floors above; pid: issue #19's (gust IAE and effort against PID)")
    ap.add_argument("--iae-share", type=float, default=0.8, help="--versus pid: share of rows with IAE <= PID's")
    ap.add_argument("--iae-cap", type=float, default=1.25, help="--versus pid: largest IAE / PID's on any row")
    ap.add_argument("--effort-limit", type=float, default=2.0, help="--versus pid: effort, smoothness / PID's")
    ap.add_argument("--noise-rows", nargs="+", default=["nominal", "noise", "vehicle=realistic"],
                    help="--versus pid: rows (prefixes) whose effort and smoothness are checked; on the realistic "
                         "base vehicle every row has its noise, nominal is the preset itself")
    args = ap.parse_args()
    (versus_pid if args.versus == "pid" else versus_fuzzy)(args)


if __name__ == "__main__":
    main()
