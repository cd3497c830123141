#!/bin/bash
# issue 36: Ant's first lines alone; Hopper's first and second evolve with a fresh Inductor cache, and eager
cd "$(git rev-parse --show-toplevel)"  # the repository root
stamp() { python3 -c '
import sys, time
t0 = float(sys.argv[1])
buf = ""
while True:
    ch = sys.stdin.read(1)
    if not ch: break
    if ch in "\r\n":
        if buf.strip(): print(f"{time.time()-t0:7.1f}s {buf}", flush=True)
        buf = ""
    else: buf += ch
' "$1"; }
echo "=== ant gp.pop=50 first lines $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
t0=$(date +%s.%N)
timeout 75 .venv/bin/python recipes/evolve.py env=ant gp.pop=50 logger.mode=disabled hydra.run.dir=/tmp/ant_first 2>&1 | stamp $t0 | grep -v Warning | head -40
pkill -f "hydra.run.dir=/tmp/ant_first"; sleep 3
X=$(mktemp -d)
H="env=hopper gp.pop=2 gp.generations=1 algo.frames=32768 fitness.seeds=1 select.top_k=0 evaluator.workers=1 logger.mode=disabled"
for name in cold warm; do
  echo "=== hopper evolve, compile auto, $name Inductor cache $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  t0=$(date +%s.%N)
  XDG_CACHE_HOME=$X .venv/bin/python recipes/evolve.py $H hydra.run.dir=/tmp/hop_$name 2>&1 | stamp $t0 > /tmp/hop_$name.log
  for pat in "^ *[0-9.]*s plan" "frames hopper: [1-9]" "evolve hopper: .*1/2" "evolve hopper: .*2/2" "reward for"; do grep -m1 -E "$pat" /tmp/hop_$name.log; done
  echo "wall $(python3 -c "import time;print(round(time.time()-$t0,1))") s"
done
echo "=== hopper evolve, eager (algo.compile=false) $(date +%T)"
t0=$(date +%s.%N)
.venv/bin/python recipes/evolve.py $H algo.compile=false hydra.run.dir=/tmp/hop_eager 2>&1 | stamp $t0 > /tmp/hop_eager.log
for pat in "^ *[0-9.]*s plan" "frames hopper: [1-9]" "evolve hopper: .*1/2" "evolve hopper: .*2/2" "reward for"; do grep -m1 -E "$pat" /tmp/hop_eager.log; done
echo "wall $(python3 -c "import time;print(round(time.time()-$t0,1))") s"
echo "=== done $(date +%T)"
