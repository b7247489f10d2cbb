#!/usr/bin/env bash
# Reproduces the sweeps of docs/tracking.md: the JSON reports go to out/tracking/, the plots to
# docs/img/, and docs/tracking-tables.py writes the page's tables from them. Every sweep is
# seeded (seed 0) and shardable (add --shard I/N and merge with `nhpid sweep --merge`); a run
# takes a few minutes on two cores.
# NHPID=path/to/nhpid runs another build (no cargo build), OUT and IMG redirect the reports and
# the plots (docs/tracking-compare.py compares two such runs).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${NHPID:-}" ]; then cargo build --release --quiet; fi
nhpid=${NHPID:-target/release/nhpid}
out=${OUT:-out/tracking}
img=${IMG:-docs/img}
mkdir -p "$out" "$img"
sweep() { # name spec axes args...
    local name=$1 spec=$2 axes=$3
    shift 3
    echo "== $name"
    "$nhpid" sweep "specs/tracking/$spec" --tol 1e-4 --json "$out/$name.json" \
        --svg "$img/tracking-$name.svg" --axes "$axes" "$@"
}
# the unicycle: circles with the paper's Morse function, then with the steering one
sweep circle-paper unicycle_circle.nhpid radius,rate --samples 400 --box x=1:3 \
    --gain-box radius=0.5:4 --gain-box rate=-1:1 --t-end 100
sweep circle-steer unicycle_se2_circle.nhpid radius,rate --samples 400 --box P.x=1:3 \
    --gain-box radius=0.5:4 --gain-box rate=-1:1 --t-end 100
# straight lines: speed against the steering gain, and speed against the initial offset
sweep line-steer unicycle_se2_line.nhpid speed,steer --samples 600 --box P.x=-1:1 \
    --box P.y=-2:2 --box P.theta=-1:1 --gain-box speed=-3:3 --gain-box steer=-3:3 --t-end 100
sweep line-offset unicycle_se2_line.nhpid speed,P.y --samples 400 --box P.x=-1:1 \
    --box P.y=-3:3 --box P.theta=-1:1 --gain-box speed=-1:1 --t-end 100
# the same start, a line at 0.5 m/s against a fixed point (speed 0) and a reference that stops
sweep line-moving unicycle_se2_line.nhpid P.x,P.y --samples 300 --box P.x=-1:1 \
    --box P.y=-2:2 --box P.theta=-1:1 --t-end 200
sweep line-fixed unicycle_se2_line.nhpid P.x,P.y --samples 300 --box P.x=-1:1 \
    --box P.y=-2:2 --box P.theta=-1:1 --t-end 200 --set speed=0
sweep stop unicycle_se2_stop.nhpid distance,tau --samples 300 --box P.x=-1:1 \
    --box P.y=-2:2 --box P.theta=-1:1 --gain-box distance=0.5:5 --gain-box tau=1:10 --t-end 200
# figure-eights (forward), steering and the paper's Morse function
sweep eight-steer unicycle_se2_eight.nhpid size,rate --samples 300 --box P.x=-1:1 \
    --box P.y=-1:1 --box P.theta=-1:1 --gain-box size=0.5:4 --gain-box rate=0.05:1 --t-end 150
sweep eight-paper unicycle_se2_eight.nhpid size,rate --samples 300 --box P.x=-1:1 \
    --box P.y=-1:1 --box P.theta=-1:1 --gain-box size=0.5:4 --gain-box rate=0.05:1 \
    --t-end 150 --set steer=0
# the spherical robot: rolling lines (speed, direction), and rolling to a stop
sweep sphere-line sphere_line.nhpid speed,heading --samples 300 --box x=-1:1 --box y=-1:1 \
    --gain-box speed=-2:2 --gain-box heading=-3.14159:3.14159 --t-end 100
sweep sphere-line-long sphere_line.nhpid speed,heading --samples 150 --box x=-1:1 \
    --box y=-1:1 --gain-box speed=-2:2 --gain-box heading=-3.14159:3.14159 --t-end 400
sweep sphere-stop sphere_stop.nhpid distance,tau --samples 300 --box x=-1:1 --box y=-1:1 \
    --gain-box distance=0.2:3 --gain-box tau=1:10 --t-end 100
# single runs for the figures: path (with the reference dashed) and tracking error
run() { # name spec t_end args...
    local name=$1 spec=$2 t=$3
    shift 3
    echo "== $name"
    "$nhpid" simulate "specs/tracking/$spec" --t-end "$t" --plot "$out/$name.svg" "$@" >/dev/null
    for kind in path tracking; do
        [ -f "$out/$name-$kind.svg" ] && cp "$out/$name-$kind.svg" "$img/tracking-$name-$kind.svg"
    done
    return 0
}
run circle-paper unicycle_circle.nhpid 100
run circle-steer unicycle_se2_circle.nhpid 100
run eight-steer unicycle_se2_eight.nhpid 100
run eight-paper unicycle_se2_eight.nhpid 100 --set steer=0
run free-body free_body.nhpid 40
# single runs for the tables of docs/tracking.md (docs/tracking-tables.py reads them)
probe() { # name spec t_end args...
    local name=$1 spec=$2 t=$3
    shift 3
    echo "== run-$name"
    "$nhpid" simulate "specs/tracking/$spec" --t-end "$t" --json "$out/run-$name.json" "$@" >/dev/null
}
probe circle-paper unicycle_circle.nhpid 200
probe circle-steer unicycle_se2_circle.nhpid 300
probe stop unicycle_se2_stop.nhpid 800
probe free-body free_body.nhpid 40
for speed in 0.1 0.25 0.5 1 2; do
    probe "sphere-$speed" sphere_line.nhpid 400 --set "speed=$speed"
done
OUT="$out" python3 docs/tracking-tables.py --out "$out"
