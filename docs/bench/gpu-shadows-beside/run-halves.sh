#!/usr/bin/env bash
# time.txt and friends on two binaries: main (4a100d6, the kernels of 430ecef) and the
# change that traces each level's shadow rays beside the next level's rays (fused).
set -u
for f in .gl/*.deb; do dpkg -x "$f" / 2>/dev/null; done; ldconfig
for b in base fused fused2; do gunzip -kf .gl/paprsek-$b.gz; chmod +x .gl/paprsek-$b; done
R=/tmp/r10; mkdir -p $R
if ! .gl/paprsek-base devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  .gl/paprsek-base devices > "$R/devices.txt" 2>&1
fi
nvidia-smi --query-gpu=timestamp,name,clocks.sm,clocks.mem,power.draw --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
{
  date -u
  for s in scenes/thesis/time.txt scenes/thesis/test.txt scenes/bench/generated-111-5.txt scenes/bench/room-121-5.txt scenes/bench/time-matte.txt; do
    .gl/paprsek-base render $s -o /tmp/a.pfm -q; .gl/paprsek-fused render $s -o /tmp/b.pfm -q
    .gl/paprsek-fused2 render $s -o /tmp/c.pfm -q
    echo "$s fused $(cmp -s /tmp/a.pfm /tmp/b.pfm && echo same-bits || echo BITS-DIFFER) fused2 $(cmp -s /tmp/a.pfm /tmp/c.pfm && echo same-bits || echo BITS-DIFFER)"

  done
  for r in 1 2 3; do
    [ $r -gt 1 ] && [ $SECONDS -gt 240 ] && break
    for args in "scenes/thesis/time.txt" "scenes/thesis/time.txt --png" "scenes/bench/generated-111-5.txt" "scenes/thesis/time.txt --width 1920 --height 1080"; do
      for mode in base fused fused2; do
        f=$(.gl/paprsek-$mode profile $args --repeat 30 --warmup 10 --no-ray-counts 2>&1 | grep -E '^frame time|^shadow |^trace |^trace_shadow |^resolve ' | tr '\n' ' ' | tr -s ' ')
        echo "round $r | $args | $mode | $f"
      done
    done
  done
  date -u
} > "$R/frames.txt" 2>&1
kill $CLOCKS
cp .gl/paprsek-fused /tmp/r10/ 2>/dev/null; rm -f /tmp/r10/paprsek-fused
tar -C /tmp -czf "$OUT/r10.tar.gz" r10
sed 's/(first kernel to frame buffer on the host; /(/' $R/frames.txt
