#!/bin/bash
# issue 13: clear_frames tuning, the selection, then judging, by docs/results/driving-persist/rule.md (run from the repository root; it was run as runs/persist.sh)
set -x
cd "$(dirname "$0")/../../.."
E=.venv/bin/evorob
P=runs/driving/programs/frames-seed16
for K in 2 4 8; do
  uptime
  nice -n 10 $E vision compare --program $P --first-world 100 --worlds 10 --minutes 2 --seeds 3 --controller ours --no-trajectories -j 2 --set ours.clear_frames=$K -o runs/driving/persist-tuning-k$K
done
K=$(.venv/bin/python - <<'P'
import csv
best=(8/361*100,0)
res=[]
for k in (2,4,8):
    r=list(csv.DictReader(open(f"runs/driving/persist-tuning-k{k}/drives.csv")))
    c=sum(int(x["collisions"]) for x in r); d=sum(float(x["distance_m"]) for x in r)
    rate=100*c/d
    res.append((rate,k))
sel=min(res)
print(sel[1] if sel[0] < 8/361*100 else 0)
P
)
echo SELECTED=$K
echo $K > runs/driving/persist-selected
[ "$K" = 0 ] && { echo REJECTED; exit 0; }
uptime
nice -n 10 $E vision compare --program truth --program $P --program horswill --program lorigo --first-world 400 --worlds 10 --minutes 2 --seeds 3 --controller ours --no-trajectories -j 2 --set ours.clear_frames=$K -o runs/driving/persist-judge
uptime
nice -n 10 $E vision compare --program truth --program $P --first-world 400 --worlds 10 --minutes 2 --seeds 3 --controller ours --no-trajectories -j 2 -o runs/driving/persist-judge-k0
uptime
echo PIPELINE-DONE
