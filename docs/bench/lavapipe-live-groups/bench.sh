#!/usr/bin/env bash
# before: 1d9ec80, after: dd6a8df (the thesis schedule's live groups in the CPU shape)
set -u
cd /work/main
O=/tmp/paprsek-main; N=/tmp/paprsek-live; R=/tmp/lg/out; mkdir -p $R
export PAPRSEK_PIPELINE_CACHE=off
{
date -u
echo "## same bits: committed scenes, thesis schedule, 96x72, f32 and f64"
for s in scenes/*/*.txt; do
  for p in f32 f64; do
    $O render $s --schedule thesis --width 96 --height 72 --precision $p -o /tmp/lg/o.pfm -q 2>/tmp/lg/oe.txt; oc=$?
    $N render $s --schedule thesis --width 96 --height 72 --precision $p -o /tmp/lg/n.pfm -q 2>/tmp/lg/ne.txt; nc=$?
    if [ $oc -ne 0 ] || [ $nc -ne 0 ]; then echo "$s $p exit $oc $nc: $(head -c 120 /tmp/lg/ne.txt)"; continue; fi
    cmp -s /tmp/lg/o.pfm /tmp/lg/n.pfm && echo "$s $p same" || echo "$s $p DIFFER"
  done
done
} > $R/same.txt 2>&1
{
date -u
for round in 1 2; do
  for b in $O $N; do
    for sc in scenes/thesis/example.txt /tmp/ex_away.txt; do
      echo "== round $round $b $sc 960x540 depth 6"
      $b profile $sc --width 960 --height 540 --depth 6 --schedule thesis --repeat 1 --warmup 0 2>&1 | grep -E "^(find|direct|continue|indirect|prim|final)|frame time|useful"
    done
  done
done
} > $R/profile-960.txt 2>&1
{
date -u
for round in 1 2; do
  for s in time test house0 house1 house2 house3 example; do
    for b in $O $N; do
      echo "== round $round $s $b"
      $b profile scenes/thesis/$s.txt --schedule thesis --repeat 1 --warmup 1 2>&1 | grep -E "frame time|useful"
    done
  done
done
} > $R/profile-thesis-scenes.txt 2>&1
{
date -u
for b in $O $N $N $O; do
  /usr/bin/time -f "$b %e s" $b render scenes/thesis/example.txt --width 1920 --height 1080 --depth 6 --schedule thesis -o /tmp/lg/x.pfm -q
done
for b in $N $N; do
  /usr/bin/time -f "cpu reference %e s" $b render scenes/thesis/example.txt --width 1920 --height 1080 --depth 6 --backend cpu -o /tmp/lg/c.pfm -q
done
} > $R/whole-1080p.txt 2>&1
echo done > $R/done
