#!/usr/bin/env bash
# main (9af3b71) vs `inline`: trace traces each shadow ray itself (no shadow queue)
set -u
date -u
for r in $(seq 1 4); do
  for s in /work/main/scenes/bench/generated-111-5.txt /work/main/scenes/thesis/time.txt; do
    for b in /tmp/base-paprsek /tmp/band/paprsek-inl; do
      printf '%-7s %-22s ' "$(case $b in *inl) echo inline;; *) echo main;; esac)" "$(basename $s)"
      $b profile $s --repeat 3 --warmup 1 2>&1 | awk '/^(trace|shadow) /{printf "%s %s  ", $1, $5} /^frame time/{print "frame", $3}'
    done
  done
done
date -u
