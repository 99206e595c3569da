#!/bin/bash
# issue 13: escape_m gate on the tuning worlds, then judging on new worlds 500-509,
# by docs/results/driving-escape/rule.md (run from anywhere). The first version's gate
# wrote runs/driving/escape-tuning (renamed escape-tuning-v1, it failed); this is the second's.
set -x
cd "$(dirname "$0")/../../.."
E=.venv/bin/evorob
P=runs/driving/programs/frames-seed16
C="--minutes 2 --seeds 3 --controller ours --no-trajectories -j 2"
uptime
nice -n 10 $E vision compare --program truth --program $P --first-world 100 --worlds 10 $C --set ours.escape_m=3.0 -o runs/driving/escape-tuning-v2
GATE=$(.venv/bin/python - <<'P'
import csv
def rate(path, name=None):
    r = [x for x in csv.DictReader(open(path)) if name is None or name in x["perception"]]
    return 100 * sum(int(x["collisions"]) for x in r) / sum(float(x["distance_m"]) for x in r)
new = "runs/driving/escape-tuning-v2/drives.csv"
ok = rate(new, "truth") <= rate("runs/driving/tuning-truth/drives.csv") and rate(
    new, "frames-seed16") <= rate("runs/driving/tuning-frames/drives.csv")
print("pass" if ok else "fail")
P
)
echo GATE=$GATE
echo $GATE > runs/driving/escape-gate
[ "$GATE" = pass ] || { echo NOT-JUDGED; exit 0; }
uptime
nice -n 10 $E vision compare --program truth --program $P --first-world 500 --worlds 10 $C --set ours.escape_m=3.0 -o runs/driving/escape-judge
uptime
nice -n 10 $E vision compare --program truth --program $P --first-world 500 --worlds 10 $C -o runs/driving/escape-judge-e0
uptime
echo PIPELINE-DONE
