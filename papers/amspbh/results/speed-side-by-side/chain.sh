#!/usr/bin/env bash
# Side by side: acdbdb2 (issue 26's commit) vs HEAD on acdbdb2's quick default, seeds 0-2, ABBA order.
set -u
export OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
D=/work/runs/side
PY=/work/main/.venv/bin/python
old() { ( cd /tmp && PYTHONPATH=/work/old /usr/bin/time -v $PY -m skyduel.cli run --seed $1 --out $D/old-s$1 --quiet > $D/old-s$1.log 2> $D/old-s$1.time ); }
new() { ( cd /tmp && /usr/bin/time -v /work/main/.venv/bin/skyduel run $D/old_default.toml --seed $1 --out $D/new-s$1 --quiet > $D/new-s$1.log 2> $D/new-s$1.time ); }
echo "start $(date -u +%FT%TZ) new=$(git -C /work/main rev-parse --short HEAD) old=acdbdb2" > $D/chain.out
for step in "old 0" "new 0" "new 1" "old 1" "old 2" "new 2"; do
  set -- $step
  echo "$1 s$2 begin $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $D/chain.out
  $1 $2
  echo "$1 s$2 end $(date -u +%FT%TZ) rc $?" >> $D/chain.out
done
echo done > $D/chain.done
