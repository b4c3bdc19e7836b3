#!/usr/bin/env bash
# Does a frame cut in tiles overlap one tile's copy to the host with the next tile's kernels
# on the H100? time.txt at 700x700 and 1920x1080 with PAPRSEK_MEMORY_BUDGET forcing 1-4
# tiles; the same bits whatever the tiles; a trace of each.
set -u
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
gunzip -kf .gl/paprsek.gz; chmod +x .gl/paprsek
R=/tmp/r3; mkdir -p $R
N=.gl/paprsek
if ! $N devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  $N devices > "$R/devices.txt" 2>&1
fi
nvidia-smi > "$R/nvidia-smi.txt" 2>&1
nvidia-smi --query-gpu=timestamp,clocks.sm,clocks.mem,power.draw,temperature.gpu,utilization.gpu --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
T=scenes/thesis/time.txt
date -u > "$R/same.txt"
$N render $T -o /tmp/t1.pfm -q
for b in 400000000 270000000 200000000; do
  PAPRSEK_MEMORY_BUDGET=$b $N render $T -o /tmp/tb.pfm -q
  echo "budget $b $(cmp -s /tmp/t1.pfm /tmp/tb.pfm && echo same-bits || echo BITS-DIFFER)" >> "$R/same.txt"
done
{
  date -u
  for round in 1 2 3; do
    for b in none 400000000 270000000 200000000; do
      for out in floats png; do
        extra=""; [ $out = png ] && extra="--png"
        printf '== round %s budget %s %s: ' $round $b $out
        if [ $b = none ]; then
          $N profile $T --repeat 30 --warmup 10 --no-ray-counts $extra 2>&1 | grep -E "^frame time|^memory" | tr '\n' ' '
        else
          PAPRSEK_MEMORY_BUDGET=$b $N profile $T --repeat 30 --warmup 10 --no-ray-counts $extra 2>&1 | grep -E "^frame time|^memory" | tr '\n' ' '
        fi
        echo
      done
    done
  done
  for round in 1 2; do
    for b in none 3200000000 1600000000; do
      printf '== 1080p round %s budget %s floats: ' $round $b
      if [ $b = none ]; then
        $N profile $T --width 1920 --height 1080 --repeat 10 --warmup 3 --no-ray-counts 2>&1 | grep -E "^frame time|^memory" | tr '\n' ' '
      else
        PAPRSEK_MEMORY_BUDGET=$b $N profile $T --width 1920 --height 1080 --repeat 10 --warmup 3 --no-ray-counts 2>&1 | grep -E "^frame time|^memory" | tr '\n' ' '
      fi
      echo
    done
  done
} > "$R/tiles.txt" 2>&1
$N profile $T --repeat 30 --warmup 10 --no-ray-counts --trace $R/trace-1tile.json > /dev/null 2>&1
PAPRSEK_MEMORY_BUDGET=400000000 $N profile $T --repeat 30 --warmup 10 --no-ray-counts --trace $R/trace-2tiles.json > /dev/null 2>&1
kill $CLOCKS
tar -C /tmp -czf "$OUT/r3.tar.gz" r3
