#!/usr/bin/env bash
# usage: ab.sh ROUNDS SCENE BIN_A BIN_B [extra args]
R=$1; S=$2; A=$3; Bb=$4; shift 4
for r in $(seq $R); do
  for b in $A $Bb; do
    printf '%-22s ' "$(basename $b)"
    $b profile $S --repeat 3 --warmup 1 "$@" 2>&1 | awk '/^(trace|shadow|resolve) /{printf "%s %s  ", $1, $5} /^frame time/{print "frame", $3}'
  done
done
