#!/usr/bin/env bash
# Where the wavefront's frame of the sparse scene goes on lavapipe (main 647289a):
# trace at depth 0 with and without the scene's lights, and a timing-only build whose trace
# writes the queues' entries as 16-byte words (`words`). The sparse scene without lights is
# scenes/bench/generated-111-5.txt with its <Light> block removed (sparse-nolights.txt).
set -u
M=$HOME/.cache/paprsek-target/release/paprsek; W=/tmp/paprsek-w
S=/work/main/scenes/bench/generated-111-5.txt; N=/tmp/bal/sparse-nolights.txt
date -u
echo "## trace at depth 0, wavefront: frames' trace totals min..max, ms (--repeat 5 --warmup 1)"
for r in 1 2 3 4 5; do
  for s in $S $N; do
    printf '%-24s ' "$(basename $s)"
    $M profile $s --depth 0 --schedule wavefront --repeat 5 --warmup 1 2>&1 | awk '/^trace /{print $5}'
  done
done
echo "## depth 4: trace and shadow totals min..max, frame median, ms (--repeat 8 --warmup 1)"
for r in 1 2 3; do
  for b in $M $W; do
    printf '%-8s ' "$([ $b = $M ] && echo main || echo words)"
    $b profile $S --repeat 8 --warmup 1 2>&1 | awk '/^(trace|shadow) /{printf "%s %s  ", $1, $5} /^frame time/{print "frame", $3}'
  done
done
