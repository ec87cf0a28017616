"""The per-vehicle summary table of docs/robustness_summary.md, from ``quadhover robustness`` runs.

    quadhover robustness --out runs/rob_ideal
    quadhover robustness --vehicle realistic --out runs/rob_realistic
    quadhover robustness --vehicle crazyflie --policies pretrained pretrained-robust pretrained-crazyflie \\
        fuzzy fuzzy-tuned fuzzy-cascade pid lqr --out runs/rob_crazyflie
    python benchmarks/robustness_summary.py runs/rob_ideal runs/rob_realistic runs/rob_crazyflie

One table per run folder (its ``summary.json``): a row per perturbation, a column per policy; each cell the
crashed episodes of ``gust`` in bold, else ``0 · `` the gust's altitude IAE (IQM, m·s); a perturbation flown on
``turbulence`` only (``dryden=...``) gives its turbulence crashes; the last row counts the crashed episodes of
every cell, every scenario.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def table(summary: dict) -> list[str]:
    """The Markdown lines of one run's table."""
    gust = summary["gust"]
    policies = list(next(iter(gust["crashed"].values())))
    lines = ["| perturbation | " + " | ".join(policies) + " |", "|---|" + "---:|" * len(policies)]
    for pert, row in gust["crashed"].items():
        cells = [f"**{int(row[p][0])}**" if row[p][0] else f"0 · {gust['iae'][pert][p][0]:.3g}" for p in policies]
        lines.append(f"| `{pert}` | " + " | ".join(cells) + " |")
    for pert, row in summary.get("turbulence", {}).get("crashed", {}).items():
        if pert not in gust["crashed"]:
            lines.append(f"| `{pert}` | " + " | ".join(f"turbulence: {int(row[p][0])}" for p in policies) + " |")
    totals = {p: 0 for p in policies}
    episodes = 0
    for scenario in summary.values():
        for row in scenario["crashed"].values():
            for p in policies:
                totals[p] += int(row[p][0])
            episodes += int(row[policies[0]][1])
    lines.append(f"| **all cells: crashed episodes of {episodes}** | " + " | ".join(str(totals[p]) for p in policies)
                 + " |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="quadhover robustness output folders")
    args = ap.parse_args()
    for run in args.runs:
        summary = json.loads((run / "summary.json").read_text())
        vehicle = json.loads((run / "config.json").read_text()).get("vehicle", "ideal")
        print(f"### `{vehicle}` ({run})\n")
        print("\n".join(table(summary)) + "\n")


if __name__ == "__main__":
    main()
