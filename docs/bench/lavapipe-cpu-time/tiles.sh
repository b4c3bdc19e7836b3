#!/usr/bin/env bash
# The whole process at 700x700, depth 4, of the build before (tiles as large as a binding
# may span) and after (a CPU device's tiles within 64 MiB), and of the CPU reference, in
# alternating rounds; then each build's warm frames. Usage: tiles.sh BEFORE AFTER ROUNDS
set -u
before=$1 after=$2 rounds=$3
S=$(dirname "$0")/../../../scenes
scenes="bench/generated-111-5.txt thesis/time.txt bench/room-121-5.txt"
for s in $scenes; do "$before" render "$S/$s" -o /tmp/warm.png -q; done
for r in $(seq 1 "$rounds"); do
  for s in $scenes; do
    b=$( { /usr/bin/time -f %e "$before" render "$S/$s" -o /tmp/b.png -q; } 2>&1 )
    a=$( { /usr/bin/time -f %e "$after" render "$S/$s" -o /tmp/a.png -q; } 2>&1 )
    c=$( { /usr/bin/time -f %e "$after" render "$S/$s" --backend cpu -o /tmp/c.png -q; } 2>&1 )
    echo "round $r $(basename "$s" .txt): before $b after $a cpu $c"
  done
done
for r in 1 2; do
  for s in $scenes; do
    for build in before after; do
      bin=$before; [ $build = after ] && bin=$after
      f=$("$bin" profile "$S/$s" --repeat 3 --warmup 1 --no-ray-counts 2>&1 | grep '^frame time' | cut -d' ' -f3)
      echo "frames $r $(basename "$s" .txt) $build: $f ms"
    done
  done
done
