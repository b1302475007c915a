#!/bin/sh
# The run store of docs/knee.md section 6's convergence study (issue 21.4) and its committed CSVs, in one command:
#
#     sh examples/solo_knee_study.sh                 # from the repository's root; STORE=... to put the store elsewhere
#
# Every step resumes (--resume): run it again after an interruption and only the missing work units are computed.
# One worker per step, niced (each 600-block Solo-12 run is 1.5-3 CPU-minutes); docs/knee.md gives the wall times.
set -eu
STORE=${STORE:-adaptix-runs/knee/solo-knee.db}
FOUR=stride_angle,step_height,knee_stiffness,knee_rest_angle
mkdir -p "$(dirname "$STORE")" docs/knee

# 1. the offline search the online runs are measured against (CMA-ES, 160 noiseless 20 s evaluations in 10
#    generations of 16, then its best point over 5 grounds), and the first, smaller one (8 x 8, sigma 0.25)
nice -n 10 python examples/solo_knee_offline.py --store "$STORE" --resume --csv docs/knee/solo-knee-offline-4-pop16.csv
nice -n 10 python examples/solo_knee_offline.py --store "$STORE" --resume --budget 64 --popsize 8 --sigma 0.25 \
    --name solo-knee-offline-4 --csv docs/knee/solo-knee-offline-4-pop8.csv
# 2. the 4-parameter runs with the cma adapter on 10 seeds, and with the fore/hind knee stiffness split adapted too
#    (5 parameters, the same seeds); trend-spsa's first 2 seeds
nice -n 10 adaptix montecarlo --plant solo12 --adapter cma --adapt $FOUR --runs 10 --blocks 600 \
    --workers 1 --store "$STORE" --name solo-knee-4-cma --resume -q --out adaptix-runs/knee/solo-knee-4-cma
nice -n 10 adaptix montecarlo --plant solo12 --adapter cma --adapt $FOUR,knee_stiffness_asymmetry \
    --runs 10 --blocks 600 --workers 1 --store "$STORE" --name solo-knee-5-cma --resume -q \
    --out adaptix-runs/knee/solo-knee-5-cma
nice -n 10 adaptix montecarlo --plant solo12 --adapter trend-spsa --adapt $FOUR --runs 2 --blocks 600 \
    --workers 1 --store "$STORE" --name solo-knee-4-trend --resume -q --out adaptix-runs/knee/solo-knee-4-trend
# 2b. a local offline search (sigma 0.05, 6 x 8) from where cma's run 0 ended (its last 100 blocks' means), and
#     that point itself measured as the searches measure (5 grounds, 20 s each, noiseless)
END0=stride_angle=10.01,step_height=3.47,knee_stiffness=5.86,knee_rest_angle=22.13
nice -n 10 python examples/solo_knee_offline.py --store "$STORE" --resume --budget 48 --popsize 8 --sigma 0.05 \
    --start $END0 --name solo-knee-offline-4-local --csv docs/knee/solo-knee-offline-4-local.csv
nice -n 10 adaptix sweep --plant solo12 --adapt $FOUR --grid stride_angle=10.01:10.01:1 --grid step_height=3.47:3.47:1 \
    --grid knee_stiffness=5.86:5.86:1 --grid knee_rest_angle=22.13:22.13:1 --set plant_settings.cost_noise_std=0 \
    --duration 20 --repeats 5 --workers 1 --store "$STORE" --name solo-knee-cma-end-run0 --resume -q \
    --out adaptix-runs/knee/cma-end-run0
# 3. the other adapters on the first seed (run 0 of each has the Monte Carlos' run-0 seed); compare's own tables
#    measure against --optimum, here the lowest of the offline searches' confirmed bests
BEST=$(python -c "import csv, glob; print(min(float(r['mean_cost']) for f in glob.glob('docs/knee/solo-knee-offline-4*.csv') for r in csv.DictReader(open(f)) if r['generation'] == 'best'))")
nice -n 10 adaptix compare --plant solo12 --adapt $FOUR --adapters cma,spsa,tracking-spsa,sgd-tanh --runs 1 \
    --blocks 600 --optimum "$BEST" --workers 1 --store "$STORE" --name solo-knee-4-peers --resume -q \
    --out adaptix-runs/knee/peers
# 4. the windows CSV the tables are printed from (python examples/knee_figures.py reads it back)
python examples/knee_figures.py --export docs/knee/solo-knee-windows.csv "$STORE" \
    solo-knee-4-cma solo-knee-5-cma solo-knee-4-trend solo-knee-4-peers
