#!/usr/bin/env python3
"""Compares two runs of docs/tracking-study.sh (their JSON sweep reports) and writes the table
of docs/perf/tracking-law.md: per sweep, the runs tracked / bounded / lost before and after,
how many runs changed outcome, and the median remaining tracking error |E - e| of the runs
tracked in both.

    NHPID=old/nhpid OUT=out/tracking-before IMG=out/tracking-before/img docs/tracking-study.sh
    NHPID=new/nhpid OUT=out/tracking-after IMG=out/tracking-after/img docs/tracking-study.sh
    docs/tracking-compare.py out/tracking-before out/tracking-after \\
        --title "..." --markdown docs/perf/tracking-law.md
"""

import argparse
import datetime
import json
import os
import platform
import statistics
import sys


def load(directory):
    reports = {}
    for name in sorted(os.listdir(directory)):
        if name.endswith(".json"):
            with open(os.path.join(directory, name)) as f:
                reports[name[:-5]] = json.load(f)
    return reports


def counts(report):
    s = report["summary"]
    return s["converged"], s["bounded"], s["lost"], s["failed"]


def table(before, after):
    rows = [
        "| sweep (spec) | runs | tracked before → after | bounded | lost | failed | changed outcome | median `|E − e|` of runs tracked in both, before → after |",
        "|---|---:|---|---|---|---|---:|---|",
    ]
    for name in sorted(set(before) & set(after)):
        b, a = before[name], after[name]
        rb, ra = b["results"], a["results"]
        changed = sum(1 for x, y in zip(rb, ra) if x["outcome"] != y["outcome"])
        both = [
            (x["tracking_error"], y["tracking_error"])
            for x, y in zip(rb, ra)
            if x["outcome"] == y["outcome"] == "converged"
            and x["tracking_error"] is not None
            and y["tracking_error"] is not None
        ]
        if both:
            med = "{:.3e} → {:.3e}".format(
                statistics.median(e for e, _ in both), statistics.median(e for _, e in both)
            )
        else:
            med = "–"
        cb, ca = counts(b), counts(a)
        cells = ["{} → {}".format(x, y) for x, y in zip(cb, ca)]
        spec = os.path.basename(b["spec"])
        rows.append(
            "| {} (`{}`) | {} | {} | {} | {} | {} | {} | {} |".format(
                name, spec, len(rb), cells[0], cells[1], cells[2], cells[3], changed, med
            )
        )
    return "\n".join(rows)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("before")
    p.add_argument("after")
    p.add_argument("--title", default="Tracking sweeps before and after a change")
    p.add_argument("--markdown", help="write the whole page to this file")
    args = p.parse_args()
    before, after = load(args.before), load(args.after)
    body = table(before, after)
    page = "\n".join(
        [
            "# " + args.title,
            "",
            "Written by `docs/tracking-compare.py {} {}` from two runs of "
            "`docs/tracking-study.sh` (seeded sweeps, the same samples in both; "
            "\"tracked\" is `V(E) ≤ 1e-4` over the last quarter of the run).".format(
                args.before, args.after
            ),
            "Machine: {} ({} CPUs), {}.".format(
                platform.machine(), os.cpu_count(), datetime.date.today().isoformat()
            ),
            "",
            body,
            "",
        ]
    )
    if args.markdown:
        os.makedirs(os.path.dirname(args.markdown) or ".", exist_ok=True)
        with open(args.markdown, "w") as f:
            f.write(page)
    sys.stdout.write(page)


if __name__ == "__main__":
    main()
