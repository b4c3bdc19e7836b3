#!/usr/bin/env bash
# the same binary (paprsek-ps), level-0 pixel spread on (S) and off (N, NOSPREAD=1)
set -u
B=/tmp/band/paprsek-ps
date -u
for r in $(seq 1 ${ROUNDS:-6}); do
  for s in /work/main/scenes/bench/generated-111-5.txt /work/main/scenes/thesis/time.txt; do
    for mode in N S; do
      printf '%s %-22s ' $mode "$(basename $s)"
      if [ $mode = N ]; then e="NOSPREAD=1"; else e="X=1"; fi
      env $e $B profile $s --repeat 3 --warmup 1 ${EXTRA:-} 2>&1 | awk '/^(trace|shadow) /{printf "%s %s  ", $1, $5} /^0  /{printf "L0 %s  ", $3} /^frame time/{print "frame", $3}'
    done
  done
done
date -u
