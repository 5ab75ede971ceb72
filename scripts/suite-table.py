#!/usr/bin/env python3
# The scenario suite's figures as the markdown tables of docs/estimator.md section 8, from the
# suite's own JSON (tvac-suite/1), so that the tables in the docs are reproduced, not retyped:
#
#   build/release/bin/tvac-bench suite --estimator raw --estimator paper --estimator kalman \
#       --estimator rts --json | scripts/suite-table.py
#
# One row per scenario and frame period; for each payload spread the estimators' RMSE after
# settling, mean over the seeds (the worst seed in brackets with --worst), joined by " / "; and
# how many of the judged estimator's bounds held in that row (both spreads).
import json
import sys


def main():
    worst = "--worst" in sys.argv[1:]
    unknown = [a for a in sys.argv[1:] if a != "--worst"]
    if unknown:
        sys.exit("usage: tvac-bench suite ... --json | scripts/suite-table.py [--worst]")
    try:
        suite = json.load(sys.stdin)
    except json.JSONDecodeError as e:
        sys.exit(f"suite-table: stdin is not the suite's JSON (line {e.lineno}: {e.msg})")
    if suite.get("schema") != "tvac-suite/1":
        sys.exit(f"suite-table: expected schema tvac-suite/1, got {suite.get('schema')!r}")
    estimators = suite["estimators"]
    rows, spreads = [], []
    runs = {}
    for r in suite["runs"]:
        key = (r["scenario"], r["period_s"])
        if key not in runs:
            rows.append(key)
            runs[key] = {}
        if r["spread"] not in spreads:
            spreads.append(r["spread"])
        runs[key].setdefault((r["spread"], r["estimator"]), []).append(r["rmse_c"])
    held = {}
    for c in suite["checks"]:
        h = held.setdefault((c["scenario"], c["period_s"]), [0, 0])
        h[0] += 1 if c["pass"] else 0
        h[1] += 1

    def cell(values):
        mean = sum(values) / len(values)
        return f"{mean:.2f} ({max(values):.2f})" if worst else f"{mean:.2f}"

    names = " / ".join(estimators)
    head = ["scenario", "frames"] + [f"±{s * 100:.0f} %: {names}" for s in spreads]
    head.append(f"bounds held ({suite['judged']})")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for scenario, period in rows:
        cells = [scenario, f"{period:g} s"]
        for s in spreads:
            cells.append(" / ".join(cell(runs[(scenario, period)][(s, e)]) for e in estimators))
        h = held.get((scenario, period), [0, 0])
        cells.append(f"{h[0]}/{h[1]}")
        print("| " + " | ".join(cells) + " |")
    total = sum(h[0] for h in held.values()), sum(h[1] for h in held.values())
    print(f"\n{total[0]} of {total[1]} bounds hold.")


if __name__ == "__main__":
    main()
