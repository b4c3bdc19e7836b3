#!/usr/bin/env bash
# A frame's per-launch timestamps: what they cost a GPU frame. One binary (main 9af3b71 plus
# PAPRSEK_NO_LAUNCH_STAMPS, which writes only the frame's two), alternating rounds.
set -u
for f in .gl/*.deb; do dpkg -x "$f" / 2>/dev/null; done; ldconfig
gunzip -kf .gl/paprsek-ns.gz; chmod +x .gl/paprsek-ns
R=/tmp/r5; mkdir -p $R
B=.gl/paprsek-ns
if ! $B devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  $B devices > "$R/devices.txt" 2>&1
fi
nvidia-smi > "$R/smi.txt" 2>&1
nvidia-smi --query-gpu=timestamp,name,clocks.sm,clocks.mem,power.draw --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
{
  date -u
  $B render scenes/thesis/time.txt -o /tmp/a.pfm -q
  PAPRSEK_NO_LAUNCH_STAMPS=1 $B render scenes/thesis/time.txt -o /tmp/b.pfm -q
  echo "time.txt $(cmp -s /tmp/a.pfm /tmp/b.pfm && echo same-bits || echo BITS-DIFFER)"
  for r in 1 2 3; do
    for args in "scenes/thesis/time.txt" "scenes/thesis/time.txt --png" "scenes/thesis/test.txt" "scenes/bench/generated-111-5.txt" "scenes/bench/room-121-5.txt" "scenes/thesis/time.txt --width 1920 --height 1080"; do
      for mode in stamps frame-only; do
        if [ $mode = stamps ]; then e="X=1"; else e="PAPRSEK_NO_LAUNCH_STAMPS=1"; fi
        f=$(env $e $B profile $args --repeat 30 --warmup 10 --no-ray-counts 2>&1 | grep '^frame time')
        echo "round $r | $args | $mode | $f"
      done
    done
  done
  date -u
} > "$R/frames.txt" 2>&1
kill $CLOCKS
tar -C /tmp -czf "$OUT/r5.tar.gz" r5
cat $R/frames.txt
