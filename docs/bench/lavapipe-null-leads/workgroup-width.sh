#!/usr/bin/env bash
# workgroup width 64 (main) vs 256 vs 1024: wavefront profile, trace and shadow totals, median frame
set -u
date -u
for r in $(seq 1 8); do
  for s in /work/main/scenes/bench/generated-111-5.txt /work/main/scenes/thesis/time.txt; do
    for b in /tmp/base-paprsek /tmp/band/paprsek-256 /tmp/band/paprsek-1024; do
      printf '%-5s %-22s ' "$(case $b in *256) echo 256;; *1024) echo 1024;; *) echo 64;; esac)" "$(basename $s)"
      $b profile $s --repeat 3 --warmup 1 2>&1 | awk '/^(trace|shadow) /{printf "%s %s  ", $1, $5} /^frame time/{print "frame", $3}'
    done
  done
done
date -u
