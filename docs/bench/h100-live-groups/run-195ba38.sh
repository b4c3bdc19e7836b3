#!/usr/bin/env bash
# 195ba38 (the walk's depth as a push constant) against 1d9ec80: the same bits in both
# shapes, and the thesis schedule's frames in both shapes.
set -u
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
for b in paprsek paprsek-base; do gunzip -kf .gl/$b.gz; chmod +x .gl/$b; done
R=/tmp/r2; mkdir -p $R
N=.gl/paprsek; O=.gl/paprsek-base
if ! $N devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  $N devices > "$R/devices.txt" 2>&1
fi
nvidia-smi --query-gpu=timestamp,clocks.sm,clocks.mem,power.draw,utilization.gpu --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
date -u > "$R/same.txt"
for s in scenes/thesis/*.txt scenes/bench/generated-111-5.txt scenes/bench/room-121-5.txt; do
  for p in f32 f64; do
    $O render $s --schedule thesis --width 320 --height 240 --precision $p -o /tmp/o.pfm -q 2>/dev/null
    $N render $s --schedule thesis --width 320 --height 240 --precision $p -o /tmp/n.pfm -q 2>/dev/null
    PAPRSEK_KERNEL_SHAPE=cpu $N render $s --schedule thesis --width 320 --height 240 --precision $p -o /tmp/c.pfm -q 2>/dev/null
    a=$(cmp -s /tmp/o.pfm /tmp/n.pfm && echo same-bits || echo BITS-DIFFER)
    b=$(cmp -s /tmp/n.pfm /tmp/c.pfm && echo cpu-shape-same-bits || echo CPU-SHAPE-DIFFERS)
    echo "$s $p $a $b" >> "$R/same.txt"
  done
done
{
  for round in 1 2; do
    for s in time test example; do
      for v in gpu cpu; do
        echo "== round $round $s $v"
        PAPRSEK_KERNEL_SHAPE=$v $N profile scenes/thesis/$s.txt --schedule thesis --repeat 10 --warmup 2 --no-ray-counts 2>&1 | grep -E "frame time"
      done
    done
    for v in gpu cpu; do
      echo "== round $round example 1920x1080 depth 6 $v"
      PAPRSEK_KERNEL_SHAPE=$v $N profile scenes/thesis/example.txt --width 1920 --height 1080 --depth 6 --schedule thesis --repeat 5 --warmup 1 --no-ray-counts 2>&1 | grep -E "frame time"
    done
  done
} > "$R/thesis.txt" 2>&1
kill $CLOCKS
tar -C /tmp -czf "$OUT/r2.tar.gz" r2
