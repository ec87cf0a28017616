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


def versus_pid(args) -> None:
    """Issue #19's floors, against PID: 0 crashes on hover/gust/tilted in every row, turbulence crashes <= PID's;
    gust IAE (median) <= PID's on >= 80 % of the rows and <= 1.25x PID's on every row; rotor effort and action
    smoothness (median, hover) within 2x PID's on the rows with the realistic noise (``noise_rows``)."""
    data, order = load(args.csv)
    med = lambda key, m: float(np.nanmedian(data[key][m])) if data[key][m] else np.nan  # noqa: E731
    crashes = lambda key: int(np.nansum(data[key]["crashed"]))  # noqa: E731
    misses, ratios, effort, smooth = [], [], [], []
    totals = defaultdict(int)
    print("| perturbation | crashes hover/gust/tilted/turb (PID turb) | gust IAE / PID | effort / PID "
          "| smoothness / PID |")
    print("|---|---|---:|---:|---:|")
    for pert in order:
        r = {s: (pert, s, args.policy) for s in ("hover", "gust", "tilted", "turbulence")}
        c = {s: crashes(k) for s, k in r.items()}
        for s, n in c.items():
            totals[s] += n
        pid_turb = crashes((pert, "turbulence", args.pid))
        totals["pid_turbulence"] += pid_turb
        ratio = med(r["gust"], "iae") / med((pert, "gust", args.pid), "iae")
        eff = med(r["hover"], "control_effort") / med((pert, "hover", args.pid), "control_effort")
        smo = med(r["hover"], "action_smoothness") / med((pert, "hover", args.pid), "action_smoothness")
        if np.isfinite(ratio):  # a row without gust episodes (dryden=...) has no ratio
            ratios.append(ratio)
        row_miss = []
        if c["hover"] or c["gust"] or c["tilted"]:
            row_miss.append("crashes")
        if c["turbulence"] > pid_turb:
            row_miss.append("turbulence crashes > PID")
        if ratio > args.iae_cap:
            row_miss.append(f"gust IAE > {args.iae_cap}x PID")
        if any(pert.startswith(p) for p in args.noise_rows) and np.isfinite(eff):
            effort.append(eff)
            smooth.append(smo)
            if eff > args.effort_limit:
                row_miss.append(f"effort > {args.effort_limit}x PID")
            if smo > args.effort_limit:
                row_miss.append(f"smoothness > {args.effort_limit}x PID")
        if row_miss:
            misses.append((pert, row_miss))
        print(f"| `{pert}` | {c['hover']}/{c['gust']}/{c['tilted']}/{c['turbulence']} ({pid_turb}) | {ratio:.2f} "
              f"| {eff:.2f} | {smo:.2f} |")
    ratios = np.array(ratios)
    share = float(np.mean(ratios <= 1.0))
    print()
    print(f"crashes: hover {totals['hover']}, gust {totals['gust']}, tilted {totals['tilted']}, turbulence "
          f"{totals['turbulence']} (PID {totals['pid_turbulence']})")
    print(f"gust IAE <= PID on {int((ratios <= 1.0).sum())}/{len(ratios)} rows ({100 * share:.0f} %; floor "
          f"{100 * args.iae_share:.0f} %), > 1.25x on {int((ratios > args.iae_cap).sum())}; "
          f"worst {ratios.max():.2f}x, median {np.median(ratios):.2f}x")
    if effort:
        print(f"noise rows ({', '.join(args.noise_rows)}): effort / PID worst {max(effort):.2f}, "
              f"smoothness / PID worst {max(smooth):.2f} (floor {args.effort_limit})")
    if share < args.iae_share:
        misses.append(("grid", [f"gust IAE <= PID on only {100 * share:.0f} % of rows"]))
    print("misses:", "none" if not misses else "; ".join(f"{p}: {', '.join(m)}" for p, m in misses))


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
