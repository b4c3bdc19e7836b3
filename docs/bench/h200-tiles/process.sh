#!/usr/bin/env bash
# Pipelines only for the launched kernels, on a GPU: the whole process of a render with no
# pipeline cache (every pipeline made), 0bc21ed (old) against bfa1db8+ (new), alternating;
# and the same bits.
set -u
for f in .gl/*.deb; do dpkg -x "$f" / 2>/dev/null; done; ldconfig
for b in paprsek paprsek-new; do gunzip -kf .gl/$b.gz; chmod +x .gl/$b; done
R=/tmp/r4; mkdir -p $R
O=.gl/paprsek; N=.gl/paprsek-new
if ! $N devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  $N devices > "$R/devices.txt" 2>&1
fi
nvidia-smi --query-gpu=timestamp,clocks.sm,clocks.mem,power.draw --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
{
  date -u
  for s in scenes/thesis/time.txt scenes/bench/time-matte.txt scenes/bench/generated-111-5.txt; do
    $O render $s -o /tmp/o.pfm -q; $N render $s -o /tmp/n.pfm -q
    echo "$s $(cmp -s /tmp/o.pfm /tmp/n.pfm && echo same-bits || echo BITS-DIFFER)"
  done
  for r in 1 2 3 4 5; do
    for s in scenes/thesis/time.txt scenes/bench/time-matte.txt; do
      for b in $O $N; do
        # No cache of ours, none of the driver's: every pipeline made in the process.
        t=$( { TIMEFORMAT=%R; time env PAPRSEK_PIPELINE_CACHE=off __GL_SHADER_DISK_CACHE=0 $b render $s -o /tmp/x.png -q; } 2>&1 )
        echo "round $r $(basename $s) $(basename $b) $t"
      done
    done
  done
} > "$R/process.txt" 2>&1
kill $CLOCKS
tar -C /tmp -czf "$OUT/r4.tar.gz" r4
