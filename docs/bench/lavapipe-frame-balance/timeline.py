# Samples of `perf record -F 4000` per 25 ms of one render, by thread: where only one of
# llvmpipe's two threads runs the frame's JIT code.
import re, collections, sys
rows = []
for blk in open(sys.argv[1]).read().split('\n\n'):
    l = blk.strip().split('\n')
    m = re.match(r'\s*(\d+)\s+([\d.]+):', l[0]) if l and l[0] else None
    if m:
        rows.append((float(m.group(2)), int(m.group(1)), any('perf-' in f or '[unknown]' in f for f in l[1:2])))
t0 = min(r[0] for r in rows)
jit = collections.defaultdict(collections.Counter)
for t, tid, is_jit in rows:
    if is_jit:
        jit[int((t - t0) * 1000) // 25][tid] += 1
for k in sorted(jit):
    c = jit[k]
    print(f"{k*25:5d} ms  " + "  ".join(f"{n:4d}" for _, n in sorted(c.items())))
