#!/usr/bin/env bash
S=$1; R=$2; shift 2
for r in $(seq $R); do
  line=""
  for t in "$@"; do
    if [ $t = cpu ]; then
      x=$( { /usr/bin/time -f %e /tmp/base-paprsek render $S --backend cpu -o /tmp/t.png -q; } 2>&1 )
    else
      x=$( { LP_NUM_THREADS=$t /usr/bin/time -f %e /tmp/base-paprsek render $S -o /tmp/t.png -q; } 2>&1 )
    fi
    line="$line $t:$x"
  done
  echo $line
done
