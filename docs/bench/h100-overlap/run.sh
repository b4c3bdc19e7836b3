#!/usr/bin/env bash
# time.txt and friends on three binaries: main (430ecef), main with the pixel sums as 64-bit
# atomics (a64), and the overlap prototype (ov, 9af3b71 + diff; same kernels as main otherwise).
set -u
for f in .gl/*.deb; do dpkg -x "$f" / 2>/dev/null; done; ldconfig
for b in base a64 ov hf hfa; do gunzip -kf .gl/paprsek-$b.gz; chmod +x .gl/paprsek-$b; done
R=/tmp/r8; mkdir -p $R
if ! .gl/paprsek-base devices > "$R/devices.txt" 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  .gl/paprsek-base devices > "$R/devices.txt" 2>&1
fi
nvidia-smi --query-gpu=timestamp,name,clocks.sm,clocks.mem,power.draw --format=csv -lms 100 > "$R/clocks.csv" 2>&1 &
CLOCKS=$!
{
  date -u
  for s in scenes/thesis/time.txt scenes/thesis/test.txt scenes/bench/generated-111-5.txt scenes/bench/room-121-5.txt; do
    .gl/paprsek-base render $s -o /tmp/a.pfm -q; .gl/paprsek-a64 render $s -o /tmp/b.pfm -q
    PAPRSEK_NO_LAUNCH_STAMPS=1 PAPRSEK_OVERLAP=1 .gl/paprsek-ov render $s -o /tmp/c.pfm -q
    PAPRSEK_HOST_FRAME=1 .gl/paprsek-hf render $s -o /tmp/d.pfm -q
    echo "$s a64 $(cmp -s /tmp/a.pfm /tmp/b.pfm && echo same-bits || echo BITS-DIFFER) ov $(cmp -s /tmp/a.pfm /tmp/c.pfm && echo same-bits || echo BITS-DIFFER) hf $(cmp -s /tmp/a.pfm /tmp/d.pfm && echo same-bits || echo BITS-DIFFER)"
  done
  for r in 1 2 3; do
    [ $r -gt 1 ] && [ $SECONDS -gt 200 ] && break
    for args in "scenes/thesis/time.txt" "scenes/thesis/time.txt --png" "scenes/bench/generated-111-5.txt" "scenes/thesis/time.txt --width 1920 --height 1080"; do
      for mode in base hf a64 hfa ov ovserial; do
        case $mode in
          base) c=".gl/paprsek-base";; a64) c=".gl/paprsek-a64";;
          hf) c="env PAPRSEK_HOST_FRAME=1 .gl/paprsek-hf";;
          hfa) c="env PAPRSEK_HOST_FRAME=1 .gl/paprsek-hfa";;
          ovserial) c="env PAPRSEK_NO_LAUNCH_STAMPS=1 .gl/paprsek-ov";;
          ov) c="env PAPRSEK_NO_LAUNCH_STAMPS=1 PAPRSEK_OVERLAP=1 .gl/paprsek-ov";;
        esac
        f=$($c profile $args --repeat 30 --warmup 10 --no-ray-counts 2>&1 | grep -E '^frame time|^shadow |^trace |^resolve ' | tr '\n' ' ' | tr -s ' ')
        echo "round $r | $args | $mode | $f"
      done
    done
  done
  date -u
} > "$R/frames.txt" 2>&1
kill $CLOCKS
tar -C /tmp -czf "$OUT/r8.tar.gz" r8
sed 's/(first kernel to frame buffer on the host; /(/' $R/frames.txt
