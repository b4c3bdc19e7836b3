#!/usr/bin/env bash
# Whole process of a 700x700 render by tile budget, and the CPU reference, alternating.
B=${B:-/tmp/base-paprsek}
R=$1; shift
for r in $(seq $R); do
  for s in scenes/bench/generated-111-5.txt scenes/thesis/time.txt scenes/bench/room-121-5.txt; do
    line="$(basename $s .txt)"
    for tb in "$@"; do
      if [ $tb = none ]; then a=""; else a="--tile-budget $tb"; fi
      if [ $tb = cpu ]; then a="--backend cpu"; fi
      x=$( { /usr/bin/time -f "%e/%M" $B render $s $a -o /tmp/tb.png -q; } 2>&1 )
      line="$line $tb:$x"
    done
    echo "$line"
  done
done
