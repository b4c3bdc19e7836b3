#!/usr/bin/env bash
# Workgroup width on a GPU: main 9af3b71 (64) against the same code with WORKGROUP_WIDTH 256
# and 1024, alternating rounds; and the same bits.
set -u
for f in .gl/*.deb; do dpkg -x "$f" / 2>/dev/null; done; ldconfig
for b in paprsek-ns paprsek-256 paprsek-1024; do gunzip -kf .gl/$b.gz; chmod +x .gl/$b; done
R=/tmp/r6; mkdir -p $R
if ! .gl/paprsek-ns devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  .gl/paprsek-ns devices > "$R/devices.txt" 2>&1
fi
nvidia-smi --query-gpu=timestamp,name,clocks.sm,clocks.mem,power.draw --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
{
  date -u
  for s in scenes/thesis/time.txt scenes/bench/generated-111-5.txt; do
    for b in paprsek-ns paprsek-256 paprsek-1024; do .gl/$b render $s -o /tmp/$b.pfm -q; done
    echo "$s 256 $(cmp -s /tmp/paprsek-ns.pfm /tmp/paprsek-256.pfm && echo same-bits || echo BITS-DIFFER) 1024 $(cmp -s /tmp/paprsek-ns.pfm /tmp/paprsek-1024.pfm && echo same-bits || echo BITS-DIFFER)"
  done
  for r in 1 2 3; do
    for args in "scenes/thesis/time.txt" "scenes/thesis/time.txt --png" "scenes/thesis/test.txt" "scenes/bench/generated-111-5.txt" "scenes/bench/room-121-5.txt" "scenes/thesis/time.txt --width 1920 --height 1080"; do
      for b in paprsek-ns paprsek-256 paprsek-1024; do
        f=$(.gl/$b profile $args --repeat 30 --warmup 10 --no-ray-counts 2>&1 | grep '^frame time')
        echo "round $r | $args | $b | $f"
      done
    done
  done
  date -u
} > "$R/frames.txt" 2>&1
kill $CLOCKS
tar -C /tmp -czf "$OUT/r6.tar.gz" r6
sed 's/(first kernel to frame buffer on the host; /(/' $R/frames.txt
