import json,re,collections,sys
ev=json.load(open(sys.argv[2])); ev=ev['traceEvents'] if isinstance(ev,dict) else ev
ds=sorted([e for e in ev if e.get('ph')=='X' and e.get('cat')=='kernel'], key=lambda e:e['ts'])
rows=[]
for l in open(sys.argv[1]):
    m=re.match(r'\s*(\d+)\s+([\d.]+):\s+\S+\s+(.*)\((.*)\)\s*$', l)
    if m: rows.append((float(m.group(2))*1e3,int(m.group(1)),'perf-' in m.group(4), 'kernel' in m.group(4)))
jit=[r for r in rows if r[2]]
t_end=max(r[0] for r in jit); last=max(e['ts']+e['dur'] for e in ds)/1e3; t0=t_end-(last-ds[0]['ts']/1e3)
tids=[t for t,_ in collections.Counter(r[1] for r in jit).most_common(2)]
hz=float(sys.argv[3])
f0=ds[0]['ts']/1e3  # generate is tiny; align the first JIT sample to the first launch
tot_idle=0; tot=0
for e in ds:
    a=e['ts']/1e3-f0; b=a+e['dur']/1e3
    c=collections.Counter(r[1] for r in rows if a<=r[0]-t0<b)
    n=(b-a)*hz/1000
    if n<2: continue
    idle=sum(max(0,n-c[t]) for t in tids)/ (hz/1000)
    tot_idle+=idle; tot+=e['dur']/1e3
    print(f"{e['name'][:24]:24s} t{e['args'].get('tile')} {a:8.1f} {e['dur']/1e3:7.1f} ms  " + " ".join(f"{c[t]/n*100:4.0f}%" for t in tids) + f"  idle {idle:5.1f} core-ms")
print('launch ms', round(tot,1), 'idle core-ms', round(tot_idle,1))
