#!/usr/bin/env bash
# Where the whole process's time goes on a CPU device: wall, user and system time of the
# GPU path (the default: auto, the wavefront on lavapipe) and of the CPU reference, at the
# scenes' own 700x700, depth 4, in alternating rounds; a small render's process (start-up
# and pipelines); and the CPU time of a warm frame, from profiles of 1 and of 11 frames.
# Usage: cpu-time.sh PAPRSEK ROUNDS
set -u
bin=$1 rounds=$2
S=$(dirname "$0")/../../../scenes
scenes="bench/generated-111-5.txt thesis/time.txt bench/room-121-5.txt"
timed() { { /usr/bin/time -f "%e s wall, %U s user, %S s sys" "$@" > /dev/null; } 2>&1; }
for s in $scenes; do "$bin" render "$S/$s" -o /tmp/warm.png -q; done
for r in $(seq 1 "$rounds"); do
  for s in $scenes; do
    name=$(basename "$s" .txt)
    echo "round $r $name gpu: $(timed "$bin" render "$S/$s" -o /tmp/g.png -q)"
    echo "round $r $name cpu: $(timed "$bin" render "$S/$s" --backend cpu -o /tmp/c.png -q)"
  done
  echo "round $r 8x8 gpu: $(timed "$bin" render "$S/bench/generated-111-5.txt" --width 8 --height 8 -o /tmp/g.png -q)"
done
for r in 1 2; do
  for s in $scenes; do
    name=$(basename "$s" .txt)
    for n in 1 11; do
      echo "profile $r $name --repeat $n: $(timed "$bin" profile "$S/$s" --repeat $n --warmup 0 --no-ray-counts)"
    done
    "$bin" profile "$S/$s" --repeat 1 --warmup 0 --no-ray-counts | grep -E '^(trace|shadow|resolve) ' | awk -v n="$name" '{print "first frame", n, $1, $4, "ms"}'
    "$bin" profile "$S/$s" --repeat 1 --warmup 1 --no-ray-counts | grep -E '^(trace|shadow|resolve) ' | awk -v n="$name" '{print "warm frame", n, $1, $4, "ms"}'
  done
done
