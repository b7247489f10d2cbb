#!/usr/bin/env bash
# Reproduces the tunings of docs/tuning.md: writes docs/tuning-results.md (each command and its
# own output, verbatim), the trade-off plots docs/img/tuning-*.svg, and the JSON reports and
# tuned specs under out/tuning/. Every tuning is seeded (seed 0): the same output on any
# thread count. Takes several minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
nhpid=target/release/nhpid
out=out/tuning
results=docs/tuning-results.md
mkdir -p "$out" docs/img
{
    echo "# Tuning results"
    echo
    echo "Written by \`docs/tuning-study.sh\` on $(date -u +%Y-%m-%d) ($(nproc) cores): each command and"
    echo "its own output, verbatim; the method is in [tuning.md](tuning.md)."
} > "$results"
tune() { # name title args...
    local name=$1 title=$2
    shift 2
    echo "== $name"
    local cmd="nhpid tune $* --svg docs/img/tuning-$name.svg --json $out/$name.json --write $out/${name}_tuned.nhpid"
    {
        echo
        echo "## $title"
        echo
        echo '```'
        echo "\$ $cmd"
        "$nhpid" tune "$@" --svg "docs/img/tuning-$name.svg" --json "$out/$name.json" \
            --write "$out/${name}_tuned.nhpid" 2>&1 || echo "(exit status $?)"
        echo '```'
        echo
        echo "![trade-off of $name](img/tuning-$name.svg)"
    } >> "$results"
}
# The differential drive with ±1.5 N·m wheel torques, controller at 100 Hz, the default box.
tune diffdrive "Differential drive, ±1.5 N·m wheel torques at 100 Hz" \
    specs/diffdrive.nhpid --limit tau_r=1.5 --limit tau_l=1.5 --sample-rate 100
# The rolling ball driven by three body torques of ±0.5 N·m at 100 Hz; its slow rolling mode
# needs a longer horizon, and fewer states and iterations keep the run to minutes.
tune spherical "Spherical robot, three body torques of ±0.5 N·m at 100 Hz" \
    tests/data/spherical_robot_torques.nhpid --limit tau_0=0.5 --limit tau_1=0.5 \
    --limit tau_2=0.5 --sample-rate 100 --t-end 40 --samples 8 --screen 8 --starts 2 \
    --iterations 15
check() { # name title args...: score the gains of a spec, without searching
    local name=$1 title=$2
    shift 2
    echo "== $name"
    {
        echo
        echo "## $title"
        echo
        echo '```'
        echo "\$ nhpid tune $* --screen 0 --starts 0"
        "$nhpid" tune "$@" --screen 0 --starts 0 2>&1 || echo "(exit status $?)"
        echo '```'
    } >> "$results"
}
# The tuned specs as written, each scored on four times as many fresh initial states (seed 1).
check diffdrive-check "Check: the tuned diffdrive spec on 64 fresh initial states (seed 1)" \
    "$out/diffdrive_tuned.nhpid" --limit tau_r=1.5 --limit tau_l=1.5 --sample-rate 100 \
    --samples 64 --seed 1
check spherical-check "Check: the tuned spherical robot on 32 fresh initial states (seed 1)" \
    "$out/spherical_tuned.nhpid" --limit tau_0=0.5 --limit tau_1=0.5 --limit tau_2=0.5 \
    --sample-rate 100 --t-end 40 --samples 32 --seed 1
echo "wrote $results"
