#!/usr/bin/env bash
# This stop's commit (dd6a8df: the thesis schedule's lists of live workgroups, on in the CPU
# shape) on a GPU against 1d9ec80: the same bits in the GPU shape, what the CPU shape's
# launches would do for the thesis schedule on a GPU, and time.txt's frames.
set -u
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
for b in paprsek paprsek-base; do gunzip -kf .gl/$b.gz; chmod +x .gl/$b; done
R=/tmp/r; mkdir -p $R
N=.gl/paprsek; O=.gl/paprsek-base
if ! $N devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  $N devices > "$R/devices.txt" 2>&1
fi
nvidia-smi --query-gpu=name,driver_version --format=csv > "$R/gpu.txt" 2>&1
nvidia-smi --query-gpu=timestamp,clocks.sm,clocks.mem,power.draw,utilization.gpu --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
date -u > "$R/same.txt"
for s in scenes/thesis/*.txt scenes/bench/generated-111-5.txt scenes/bench/room-121-5.txt; do
  $O render $s --schedule thesis --width 320 --height 240 -o /tmp/o.pfm -q 2>/dev/null
  $N render $s --schedule thesis --width 320 --height 240 -o /tmp/n.pfm -q 2>/dev/null
  PAPRSEK_KERNEL_SHAPE=cpu $N render $s --schedule thesis --width 320 --height 240 -o /tmp/c.pfm -q 2>/dev/null
  a=$(cmp -s /tmp/o.pfm /tmp/n.pfm && echo same-bits || echo BITS-DIFFER)
  b=$(cmp -s /tmp/n.pfm /tmp/c.pfm && echo cpu-shape-same-bits || echo CPU-SHAPE-DIFFERS)
  echo "$s $a $b" >> "$R/same.txt"
done
{
  date -u
  for round in 1 2; do
    for s in time test house0 house1 house2 house3 example; do
      for v in old new cpu; do
        case $v in old) B=$O; E=;; new) B=$N; E=;; cpu) B=$N; E=cpu;; esac
        echo "== round $round $s $v"
        PAPRSEK_KERNEL_SHAPE=$E $B profile scenes/thesis/$s.txt --schedule thesis --repeat 10 --warmup 2 --no-ray-counts 2>&1 | grep -E "frame time|kernel_shape|shape"
      done
    done
    for v in old new cpu; do
      case $v in old) B=$O; E=;; new) B=$N; E=;; cpu) B=$N; E=cpu;; esac
      echo "== round $round example 1920x1080 depth 6 $v"
      PAPRSEK_KERNEL_SHAPE=$E $B profile scenes/thesis/example.txt --width 1920 --height 1080 --depth 6 --schedule thesis --repeat 5 --warmup 1 --no-ray-counts 2>&1 | grep -E "frame time|^(find|direct|continue|indirect)"
    done
  done
} > "$R/thesis.txt" 2>&1
for round in 1 2 3; do
  for b in $O $N; do
    $b profile scenes/thesis/time.txt --repeat 30 --warmup 10 --no-ray-counts > "$R/time-$(basename $b)-$round.txt" 2>&1
    $b profile scenes/thesis/time.txt --repeat 30 --warmup 10 --no-ray-counts --png > "$R/time-png-$(basename $b)-$round.txt" 2>&1
  done
done
kill $CLOCKS
tar -C /tmp -czf "$OUT/r.tar.gz" r
