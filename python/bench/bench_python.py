"""What a Python user pays on top of the Rust code: prints figures, not part of the tests.

1. One `ctl.update(q, v, dt)` from Python against the same update called from Rust in a loop
   (`Controller._time_rust_updates`, the same `controller_step` and clamp): nanoseconds per call,
   medians over interleaved rounds (each round times both, so machine load hits both alike).
   With `--callgrind`, also instructions per call: this script under
   `valgrind --tool=callgrind`, counting only inside the extension's `update` method (Python)
   and inside the Rust loop (Rust), over the number of calls.
2. The unicycle's 30 s run: `nhpid.load` + `s.simulate()` against the `nhpid simulate` process,
   and `s.simulate()` alone against the integration time the command reports, medians of
   interleaved rounds. With `--callgrind`, also instructions: one `s.simulate()` (inside the
   extension's `simulate` method) against the command's `closed_loop` (the part its reported
   time covers), both counted with callgrind's `--toggle-collect`.

    python python/bench/bench_python.py [--rounds 15] [--cli target/release/nhpid]
        [--callgrind] [--markdown docs/perf/python.md]
"""

import argparse
import datetime
import os
import pathlib
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import nhpid

ROOT = pathlib.Path(__file__).resolve().parents[2]
UNICYCLE = str(ROOT / "specs" / "unicycle.nhpid")
CALLS = 2000
# Calls made before anything is measured: more than the evaluations after which the JIT
# compiles a block (at most `MAX_CALLS` = 2048, `codegen/jit/src/threshold.rs`), so every
# figure is the compiled code's, as in a long-running loop.
WARM_UP = 10_000


def controller_rounds(rounds):
    s = nhpid.load(UNICYCLE)
    ctl = s.controller()
    q, v = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.2, -0.3])
    ctl._time_rust_updates(q, v, 0.01, WARM_UP)
    py, rust = [], []
    for _ in range(rounds):
        rust.append(ctl._time_rust_updates(q, v, 0.01, CALLS) / CALLS)
        ctl.reset()
        update = ctl.update
        started = time.perf_counter_ns()
        for _ in range(CALLS):
            update(q, v, 0.01)
        py.append((time.perf_counter_ns() - started) / CALLS)
        ctl.reset()
    return statistics.median(py), statistics.median(rust)


def simulate_rounds(rounds, cli):
    py_total, py_sim, cli_total, cli_integration = [], [], [], []
    for _ in range(rounds):
        started = time.perf_counter()
        s = nhpid.load(UNICYCLE)
        loaded = time.perf_counter()
        s.simulate(t_end=30)
        done = time.perf_counter()
        py_total.append(done - started)
        py_sim.append(done - loaded)
        started = time.perf_counter()
        out = subprocess.run([cli, "simulate", UNICYCLE, "--t-end", "30"], capture_output=True,
                             text=True, check=True, env={**os.environ, "CI": "1"}).stdout
        cli_total.append(time.perf_counter() - started)
        cli_integration.append(float(re.search(r"\(([\d.]+) ms\)", out).group(1)) / 1e3)
    return [statistics.median(x) * 1e3 for x in (py_total, py_sim, cli_total, cli_integration)]


def callgrind(*command, toggle=None):
    """The instructions `command` runs under valgrind's callgrind (those inside functions
    matching `toggle` only, when given)."""
    with tempfile.TemporaryDirectory() as d:
        out = pathlib.Path(d) / "cg.out"
        extra = [f"--toggle-collect={toggle}"] if toggle else []
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *extra,
                        *command], capture_output=True, check=True,
                       env={**os.environ, "CI": "1"})
        text = out.read_text(errors="replace")
        return int(re.search(r"^(?:summary|totals): (\d+)", text, re.M).group(1))


# The functions whose inclusive instructions each `--count` mode measures. Counting inside
# them, not the whole process, keeps out start-up and the spec's model build, whose instruction
# counts vary from run to run (hash seeds, allocation addresses) by more than thousands of calls
# cost: differences of whole runs were not reliable.
TOGGLE = {
    "python": "*Controller::__pymethod_update__*",
    "rust": "*Controller::_time_rust_updates*",
    "simulate": "*System::__pymethod_simulate__*",
}


def callgrind_per_call(mode, count):
    """Instructions per call of `mode` (this script's `--count` modes), counted inside
    `TOGGLE[mode]` only."""
    total = callgrind(sys.executable, __file__, "--count", mode, str(count),
                      toggle=TOGGLE[mode])
    if total == 0:
        raise SystemExit(f"callgrind counted nothing inside {TOGGLE[mode]}: symbol renamed?")
    return total / count


def callgrind_cli_integration(cli):
    """Instructions of the command's integration (`closed_loop`, what its reported time
    covers)."""
    return callgrind(cli, "simulate", UNICYCLE, "--t-end", "30",
                     toggle="nhpid::cli::simulate::closed_loop*")


def count_mode(mode, count):
    s = nhpid.load(UNICYCLE)
    if mode == "simulate":
        for _ in range(count):
            s.simulate(t_end=30)
        return
    ctl = s.controller()
    q, v = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.2, -0.3])
    # Each mode warms up through the other's function, which its toggle does not count.
    if mode == "rust":
        for _ in range(WARM_UP):
            ctl.update(q, v, 0.01)
        ctl._time_rust_updates(q, v, 0.01, count)
    else:
        ctl._time_rust_updates(q, v, 0.01, WARM_UP)
        for _ in range(count):
            ctl.update(q, v, 0.01)


def main():
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("--rounds", type=int, default=15)
    a.add_argument("--cli", default=str(ROOT / "target" / "release" / "nhpid"))
    a.add_argument("--callgrind", action="store_true")
    a.add_argument("--markdown")
    a.add_argument("--count", nargs=2, help=argparse.SUPPRESS)
    args = a.parse_args()
    if args.count:
        return count_mode(args.count[0], int(args.count[1]))
    py, rust = controller_rounds(args.rounds)
    lines = [
        "| measure | Python | Rust | Python − Rust |",
        "|---|---|---|---|",
        f"| `ctl.update` (unicycle), ns per call, median of {args.rounds} rounds × {CALLS} | "
        f"{py:.0f} | {rust:.0f} | {py - rust:.0f} |",
    ]
    if args.callgrind:
        ir = {mode: callgrind_per_call(mode, CALLS) for mode in ("python", "rust")}
        lines.append(f"| `ctl.update`, instructions per call (callgrind) | {ir['python']:.0f} | "
                     f"{ir['rust']:.0f} | {ir['python'] - ir['rust']:.0f} |")
    print("\n".join(lines), flush=True)
    total, sim, cli_total, cli_integration = simulate_rounds(args.rounds, args.cli)
    lines += [
        "",
        "| unicycle, 30 s run (dopri5, 201 samples), ms, median of "
        f"{args.rounds} interleaved rounds | Python | CLI | ratio |",
        "|---|---|---|---|",
        f"| `nhpid.load` + `s.simulate()` vs the `nhpid simulate` process | {total:.1f} | "
        f"{cli_total:.1f} | {total / cli_total:.2f} |",
        f"| `s.simulate()` vs the integration time the command reports | {sim:.1f} | "
        f"{cli_integration:.1f} | {sim / cli_integration:.2f} |",
    ]
    if args.callgrind:
        py_ir, cli_ir = callgrind_per_call("simulate", 1), callgrind_cli_integration(args.cli)
        lines.append(f"| `s.simulate()` vs the command's integration (`closed_loop`), million "
                     f"instructions (callgrind) | {py_ir / 1e6:.2f} | {cli_ir / 1e6:.2f} | "
                     f"{py_ir / cli_ir:.2f} |")
    table = "\n".join(lines)
    print("\n".join(lines[len(lines) - (5 if args.callgrind else 4):]))
    if args.markdown:
        machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
        doc = (
            "# Python package: what a Python user pays\n\n"
            "Written by `python python/bench/bench_python.py"
            f"{' --callgrind' if args.callgrind else ''} --markdown {args.markdown}` "
            f"on {datetime.date.today()} ({machine}); do not edit by hand.\n\n"
            f"{table}\n\n"
            "Method: the extension and the command are release builds "
            "(`pip install ./python` or `maturin develop --release`, and `cargo build --release`). The Rust column of `ctl.update` "
            "is the same update (`controller_step` and the anti-windup clamp) run in a loop from "
            "Rust inside the extension, into buffers of its own; the Python column adds the call "
            "from Python, reading `q` and `v` in place and the two numpy results written where "
            "Python receives them. `s.simulate()` also parses its keywords with the command "
            "line's parser (built once a process), computes where the run comes to rest and "
            "builds the arrays; the command prints its report instead.\n"
            + (
                "\nInstructions are callgrind's, counted only inside one function "
                "(`--toggle-collect`): the extension's `update` method for the Python column "
                "(the conversion of `q` and `v`, the update, the two arrays; not CPython's own "
                "dispatch of the call), the Rust loop for the Rust column, the extension's "
                "`simulate` method and the command's `closed_loop` for the run, over the number "
                "of calls.\n"
                if args.callgrind
                else ""
            )
        )
        pathlib.Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(args.markdown).write_text(doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
