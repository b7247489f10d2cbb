#!/usr/bin/env python3
"""Writes the measured tables of docs/tracking.md from a run of docs/tracking-study.sh.

The study leaves its sweep reports (`<sweep>.json`) and single runs (`run-<name>.json`) in
OUT (default out/tracking). This script classifies them and replaces each block of
docs/tracking.md between `<!-- BEGIN tracking-study:KEY -->` and
`<!-- END tracking-study:KEY -->` with the table it computes, so that no figure on that page is
typed by hand:

    docs/tracking-study.sh && docs/tracking-tables.py
    docs/tracking-tables.py --out out/tracking --doc docs/tracking.md --check   # exit 1 if stale
"""

import argparse
import json
import math
import os
import statistics
import sys


def load(out, name):
    with open(os.path.join(out, name + ".json")) as f:
        return json.load(f)


def gain(report, result, name):
    names = [g[0] for g in report["options"]["gain_box"]]
    return result["gains"][names.index(name)]


def tally(results):
    n = len(results)
    count = {o: sum(1 for r in results if r["outcome"] == o) for o in ("converged", "bounded", "lost", "failed")}
    return n, count


def row_counts(label, results):
    n, c = tally(results)
    failed = " ({} failed)".format(c["failed"]) if c["failed"] else ""
    return "| {} | {} of {} | {} | {}{} |".format(label, c["converged"], n, c["bounded"], c["lost"], failed)


def fmt(x):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e3:
        return "{:.3g}".format(x)
    return "{:.2e}".format(x).replace("e-0", "e-").replace("e+0", "e").replace("e+", "e")


def sample_at(run, t):
    return min(run["samples"], key=lambda s: abs(s["t"] - t))


def percent(results):
    n, c = tally(results)
    return "{:.0f} % tracked, {:.0f} % bounded, {:.0f} % lost ({} runs)".format(
        100 * c["converged"] / n, 100 * c["bounded"] / n, 100 * c["lost"] / n, n
    )


def regulation(out):
    rows = ["| sweep | tracked | bounded | lost | median remaining `|E − e|` |", "|---|---:|---:|---:|---:|"]
    for name, label in (("circle-paper", "circles (`circle-paper`)"), ("eight-paper", "figure-eights (`eight-paper`)")):
        res = load(out, name)["results"]
        errs = [r["tracking_error"] for r in res if r.get("tracking_error") is not None]
        n, c = tally(res)
        rows.append(
            "| {} | {} of {} | {} | {} | {} |".format(
                label, c["converged"], n, c["bounded"], c["lost"], fmt(statistics.median(errs)) if errs else "–"
            )
        )
    run = load(out, "run-circle-paper")
    rows += ["", "The spec's start (`specs/tracking/unicycle_circle.nhpid`), one run:", ""]
    rows += ["| t | `V(E)` | along-track error | lateral offset | heading error |", "|---:|---:|---:|---:|---:|"]
    for t in (0.0, 20.0, 200.0):
        s = sample_at(run, t)
        q, r = s["q"], s["reference"]
        dx, dy, th = q["x"] - r["x"], q["y"] - r["y"], r["theta"]
        along = math.cos(th) * dx + math.sin(th) * dy
        lateral = -math.sin(th) * dx + math.cos(th) * dy
        heading = math.remainder(q["theta"] - r["theta"], 2 * math.pi)
        rows.append(
            "| {} | {} | {} | {} | {} |".format(fmt(s["t"]), fmt(s["V"]), fmt(abs(along)), fmt(abs(lateral)), fmt(abs(heading)))
        )
    return rows


def steering(out):
    line, circle, eight, offset = (load(out, n) for n in ("line-steer", "circle-steer", "eight-steer", "line-offset"))

    def product(rep, a, b):
        return [(gain(rep, r, a) * gain(rep, r, b), r) for r in rep["results"]]

    ls = product(line, "speed", "steer")
    cs = [(gain(circle, r, "radius") * gain(circle, r, "rate"), gain(circle, r, "rate"), r) for r in circle["results"]]
    es = product(eight, "size", "rate")
    rows = ["| reference (sweep) | tracked | bounded | lost |", "|---|---:|---:|---:|"]
    rows.append(row_counts("lines, `0 < speed·steer < 1` (`line-steer`)", [r for p, r in ls if 0 < p < 1]))
    rows.append(row_counts("lines, `1 ≤ speed·steer < 2`", [r for p, r in ls if 1 <= p < 2]))
    rows.append(row_counts("lines, `speed·steer ≥ 2`", [r for p, r in ls if p >= 2]))
    rows.append(row_counts("lines, `speed·steer < 0` (reversing with the forward steering sign)", [r for p, r in ls if p < 0]))
    rows.append(row_counts("circles, forward, speed `R·ω < 1.5` (`circle-steer`)", [r for p, w, r in cs if w > 0 and p < 1.5]))
    rows.append(row_counts("circles, forward, `R·ω ≥ 1.5`", [r for p, w, r in cs if w > 0 and p >= 1.5]))
    rows.append(row_counts("circles, reversing (`ω < 0`, steer 1)", [r for p, w, r in cs if w <= 0]))
    rows.append(row_counts("figure-eights, `size·rate < 1.5` (`eight-steer`)", [r for p, r in es if p < 1.5]))
    rows.append(row_counts("figure-eights, `size·rate ≥ 1.5`", [r for p, r in es if p >= 1.5]))
    forward = [r for r in offset["results"] if gain(offset, r, "speed") >= 0.05]
    rows.append(row_counts("lines at 0.05–1 m/s, initial lateral offset up to 3 m (`line-offset`)", forward))
    run = load(out, "run-circle-steer")
    times = (20.0, 100.0, 200.0, 300.0)
    rows += ["", "The steering circle from the spec's start (`specs/tracking/unicycle_se2_circle.nhpid`), one run:", ""]
    rows += ["| t | " + " | ".join(fmt(t) for t in times) + " |", "|---" + "|---:" * len(times) + "|"]
    rows.append("| `V(E)` | " + " | ".join(fmt(sample_at(run, t)["V"]) for t in times) + " |")
    return rows


def stopping(out):
    moving, stop, fixed = (load(out, n) for n in ("line-moving", "stop", "line-fixed"))
    rows = ["| the reference, from the same random starts | tracked |", "|---|---:|"]
    for label, rep in (
        ("a line at 0.5 m/s (`line-moving`)", moving),
        ("the same line coming to rest after `distance` over `tau` (`stop`)", stop),
        ("a fixed point, speed 0 (`line-fixed`)", fixed),
    ):
        rows.append("| {} | {} |".format(label, percent(rep["results"])))
    rows += ["", "| `stop`, by the distance the reference travels | tracked |", "|---|---:|"]
    for lo, hi in ((0.5, 2.0), (2.0, 3.5), (3.5, 5.0)):
        sub = [r for r in stop["results"] if lo <= gain(stop, r, "distance") < hi or (hi == 5.0 and gain(stop, r, "distance") == hi)]
        n, c = tally(sub)
        rows.append("| {}–{} m | {} of {} |".format(fmt(lo), fmt(hi), c["converged"], n))
    run = load(out, "run-stop")
    times = (100.0, 400.0, 800.0)
    rows += ["", "From the spec's start (`specs/tracking/unicycle_se2_stop.nhpid`), one run:", ""]
    rows += ["| t | " + " | ".join(fmt(t) for t in times) + " |", "|---" + "|---:" * len(times) + "|"]
    rows.append("| `V(E)` | " + " | ".join(fmt(sample_at(run, t)["V"]) for t in times) + " |")
    return rows


SPEED_BINS = ((0.0, 0.25), (0.25, 0.5), (0.5, 1.0), (1.0, 2.0))


def sphere(out):
    rows = [
        "| reference | horizon | " + " | ".join("`|speed|` {}–{}".format(fmt(a), fmt(b)) for a, b in SPEED_BINS) + " | lost |",
        "|---|---|" + "---:|" * (len(SPEED_BINS) + 1),
    ]
    for name in ("sphere-line", "sphere-line-long"):
        rep = load(out, name)
        cells = []
        for lo, hi in SPEED_BINS:
            sub = [r for r in rep["results"] if lo <= abs(gain(rep, r, "speed")) < hi or abs(gain(rep, r, "speed")) == hi == 2.0]
            n, c = tally(sub)
            cells.append("{} of {}".format(c["converged"], n))
        n, c = tally(rep["results"])
        rows.append(
            "| rolling line (`{}`), tracked | {} s | {} | {} of {} |".format(
                name, fmt(rep["options"]["t_end"]), " | ".join(cells), c["lost"], n
            )
        )
    stop = load(out, "sphere-stop")
    n, c = tally(stop["results"])
    rows.append(
        "| rolling to a stop (`sphere-stop`, distance 0.2–3 m), tracked | {} s | {} of {} runs | | | | {} of {} |".format(
            fmt(stop["options"]["t_end"]), c["converged"], n, c["lost"], n
        )
    )
    rows += ["", "From the spec's start (`specs/tracking/sphere_line.nhpid`, `--set speed=…`), one run each:", ""]
    rows += [
        "| speed (m/s) | decay rate of `V(E)`, t = 100 → 400 (1/s) | `V(E)` at t = 400 | rotation error `|E − e|` of `Q` at t = 400 (rad) |",
        "|---:|---:|---:|---:|",
    ]
    for speed in ("0.1", "0.25", "0.5", "1", "2"):
        run = load(out, "run-sphere-" + speed)
        a, b = sample_at(run, 100.0), sample_at(run, 400.0)
        rate = math.log(a["V"] / b["V"]) / (b["t"] - a["t"]) if a["V"] > 0 and b["V"] > 0 else None
        rows.append("| {} | {} | {} | {} |".format(speed, fmt(rate), fmt(b["V"]), fmt(b["tracking_error"]["Q"])))
    return rows


def free_body(out):
    run = load(out, "run-free-body")
    times = (0.0, 4.0, 40.0)
    rows = ["| t | " + " | ".join(fmt(t) for t in times) + " | max `|QᵀQ − I|` |", "|---" + "|---:" * (len(times) + 1) + "|"]
    orth = max(s["orthogonality_error"] for s in run["samples"])
    rows.append(
        "| `|E − e|` (rad) | " + " | ".join(fmt(sample_at(run, t)["tracking_error"]["Q"]) for t in times) + " | {} |".format(fmt(orth))
    )
    return rows


BLOCKS = {"regulation": regulation, "steering": steering, "stopping": stopping, "sphere": sphere, "free-body": free_body}


def rewrite(doc, out):
    lines = doc.split("\n")
    result, i = [], 0
    seen = set()
    while i < len(lines):
        line = lines[i]
        result.append(line)
        if line.startswith("<!-- BEGIN tracking-study:"):
            key = line[len("<!-- BEGIN tracking-study:") : -len(" -->")]
            end = "<!-- END tracking-study:{} -->".format(key)
            j = i + 1
            while j < len(lines) and lines[j] != end:
                j += 1
            if j == len(lines):
                sys.exit("docs: {} has no {}".format(line, end))
            result += [""] + BLOCKS[key](out) + [""]
            result.append(end)
            seen.add(key)
            i = j
        i += 1
    missing = set(BLOCKS) - seen
    if missing:
        sys.exit("docs: no block for {}".format(", ".join(sorted(missing))))
    return "\n".join(result)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default=os.environ.get("OUT", "out/tracking"))
    p.add_argument("--doc", default="docs/tracking.md")
    p.add_argument("--check", action="store_true", help="exit 1 if the page differs from the reports")
    a = p.parse_args()
    with open(a.doc) as f:
        old = f.read()
    new = rewrite(old, a.out)
    if a.check:
        sys.exit(0 if new == old else 1)
    with open(a.doc, "w") as f:
        f.write(new)


if __name__ == "__main__":
    main()
