#!/usr/bin/env python3
# One line per recognize run: where its particles were, by ground-truth part
# (frame-0 labels from `mavric render --labels --steps 0`, same scenario and
# seed), and whether the end-effector's own particles were lost or outranked.
# usage: /usr/bin/python3 tools/recog-diag-summary.py RUN_DIR LABEL_DIR [RUN_DIR LABEL_DIR ...]
# Prints: seed, ee_error_cm, region hit, mrcp source, tip_reject, coarse
# particles on the end (hand, fingers, tool) and the best rank among them,
# the top-15 of each stage by part, and the fine survivors on the end.
import csv, json, sys, collections
import numpy as np, matplotlib.image as mi
PARTS = ['base', 'shoulder', 'upper', 'forearm', 'wrist', 'hand', 'finL', 'finR', 'tool']
END = {'hand', 'finL', 'finR', 'tool'}
def part_of(L, u, v):
    x, y = int(round(u)), int(round(v))
    if not (0 <= x < L.shape[1] and 0 <= y < L.shape[0]): return 'out'
    l = L[y, x]
    if l < 32: return 'bg' if l == 0 else ('table' if l == 1 else 'clutter')
    a, p = (l - 32) // 16, (l - 32) % 16
    return PARTS[p] if a == 0 else f'arm{a}'
args = sys.argv[1:]
print('seed err_cm hit src rej | coarse_on_end best_end_rank | coarse top15 | fine top15 | fine_on_end/fine')
for run, lab in zip(args[::2], args[1::2]):
    L = (mi.imread(lab + '/label_0000.png') * 255).round().astype(int)
    j = json.loads(open(run + '.json').read())
    rows = list(csv.DictReader(open(run + '/particles.csv')))
    st = {s: [r for r in rows if r['stage'] == s] for s in '12'}
    parts = {s: [part_of(L, float(r['u0_px']), float(r['v0_px'])) for r in st[s]] for s in '12'}
    ends = [i for i, p in enumerate(parts['1']) if p in END]
    def hist(ps): return ','.join(f'{k}:{v}' for k, v in collections.Counter(ps[:15]).most_common())
    fe = sum(p in END for p in parts['2'])
    print(f"{j['seed']:>3} {j['ee_error_cm']:6.2f} {int(j['region_hit'])} {j['mrcp_source']:4s} {j['tip_reject']:2d} | "
          f"{len(ends):2d} {ends[0] if ends else -1:3d} | {hist(parts['1'])} | {hist(parts['2'])} | {fe}/{len(parts['2'])}")
