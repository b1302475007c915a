#!/bin/sh
# The run store of docs/knee.md sections 1-5 (UPed, stage 7's model) and their tables, in one command:
#
#     sh examples/uped_knee_study.sh                  # from the repository's root; STORE=... to put the store elsewhere
#
# Every step resumes (--resume): run it again after an interruption and only the missing work units are computed;
# on the store the tables were made from (adaptix-runs/knee/uped-knee-stage7.db) it computes nothing and prints them.
# One process at a time (--executor serial); docs/knee.md gives the wall times (about an hour in all).
set -eu
STORE=${STORE:-adaptix-runs/knee/uped-knee-stage7.db}
D=examples/uped_knee
mkdir -p "$(dirname "$STORE")"
OUT=$(dirname "$STORE")/uped-stage7
sweep() { name=$1; shift; adaptix sweep $D/knee-sweep.toml "$@" --duration 30 --repeats 2 --executor serial \
    --store "$STORE" --name "$name" --out "$OUT/$name" --resume -q; }
mc() { adaptix montecarlo "$D/$1.toml" --runs 10 --executor serial --store "$STORE" --name "$2" --out "$OUT/$2" \
    --resume -q; }

sweep uped-knee-sweep --grid knee_stiffness=10:150:10 --grid knee_rest_angle=-10:20:2.5
mc mc2 mc2-600
mc mc3 mc3-600
mc mc4 mc4-600
mc mc4-stiff mc4-stiff
sweep uped-knee-sweep-fine --grid knee_stiffness=25:40:2.5 --grid knee_rest_angle=0:5:1
mc mc4-stiff-tuned mc4-stiff-tuned
mc mc4-tuned mc4-tuned
mc mc2-valley mc2-valley
mc mc4-valley mc4-valley

python examples/knee_figures.py --sweep-table uped-knee-sweep "$STORE"                 # section 1
python examples/knee_figures.py --sweep-table uped-knee-sweep-fine "$STORE"            # section 1, finer
python examples/knee_figures.py --minimum 0.2218 "$STORE" mc2-600 mc3-600 mc4-600      # section 2
python examples/knee_figures.py --basins "$STORE" mc2-600 mc3-600 mc4-600              # section 2, split
python examples/knee_figures.py --minimum 0.2218 "$STORE" mc2-600 mc4-stiff mc4-stiff-tuned mc4-tuned   # section 4
python examples/knee_figures.py --minimum 0.2218 "$STORE" mc2-valley mc4-valley        # section 4, from the valley
