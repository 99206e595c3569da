#!/bin/sh
# The evolved program (and the seed, Horswill, Lorigo) scored on rendered sets whose camera
# pitch is fixed at 31, 39.5 and 45 degrees (else the paper preset's randomised set, seed 7:
# the same hallways and obstacles at each pitch). usage: pitch.sh PROGRAM_DIR WORK_DIR
set -e
prog=$1; work=$2
for p in 31 39.5 45; do
    nice -n 10 .venv/bin/evorob vision scenes -o "$work/scenes-p$p" --seed 7 --overwrite \
        --set "randomisation.pitch_deg=[$p, $p]"
    nice -n 10 .venv/bin/evorob vision evaluate "$prog" seed horswill lorigo \
        --data "$work/scenes-p$p" --no-per-image \
        --json "docs/results/driving-evolved-diag/pitch-$p.json"
done
