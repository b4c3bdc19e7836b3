#!/usr/bin/env bash
# The whole process of the GPU path with the buffers' huge-page advice honoured (transparent
# huge pages `madvise`, the default) and ignored (`never`, the same binary), in alternating
# rounds, with PAUSE seconds before each process. Needs root (it switches
# /sys/kernel/mm/transparent_hugepage/enabled, and puts `madvise` back at the end).
# Usage: huge-pages.sh PAPRSEK ROUNDS PAUSE
set -u
bin=$1 rounds=$2 pause=$3
S=$(dirname "$0")/../../../scenes
thp=/sys/kernel/mm/transparent_hugepage/enabled
trap 'echo madvise > $thp' EXIT
for r in $(seq 1 "$rounds"); do
  for s in bench/generated-111-5.txt thesis/time.txt bench/room-121-5.txt; do
    line="round $r $(basename "$s" .txt):"
    for mode in madvise never; do
      echo $mode > $thp
      sleep "$pause"
      t=$( { /usr/bin/time -f "%e s (%S s sys)" "$bin" render "$S/$s" -o /tmp/h.png -q; } 2>&1 )
      line="$line $mode $t"
    done
    echo "$line"
  done
done
