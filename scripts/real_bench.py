#!/usr/bin/env python3
"""real_bench.py -- the fairing benchmark on real-mesh cases, scored by an independent evaluator, with CGAL.

Usage:
  python3 scripts/real_bench.py CASE_DIR... [--sheen target/release/sheen] [--cgal target/anchors/cgal_fair]
                                [--json OUT.json] [--jobs N]

For every case (a make_dent.py-style folder, e.g. from scripts/make_real_cases.py) it runs
  default      sheen fair (the defaults: targets chosen by validation, the region's outer rings fixed)
  free         sheen fair --free-border (every region vertex moves, as CGAL's fair frees them)
  bilaplacian  sheen fair --method bilaplacian (Sheen's restricted bi-Laplacian: outer rings fixed)
  cgal         CGAL 5.5 Polygon_mesh_processing::fair, continuity 1, on the same region (../shared/anchors)
  oracle       the ground truth on every vertex the default may move, the rest as in the input
and scores each with ../shared/tools/hleval.py compare (an implementation of the highlight model that shares
no code with Sheen): the RMS distance of the result's lines inside the region from the truth's lines of the
same index, over the spacing, as a ratio to the defective input. Faces that reverse orientation against the
input are counted too. Prints a Markdown table per split (tune, check) with the goals of issue 13.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

HERE = os.path.dirname(os.path.abspath(__file__))
HLEVAL = os.path.join(HERE, '..', '..', 'shared', 'tools', 'hleval.py')


def read_obj(path):
    V, F = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith('v '):
                V.append([float(t) for t in line.split()[1:4]])
            elif line.startswith('f '):
                F.append([int(t.split('/')[0]) - 1 for t in line.split()[1:4]])
    return np.array(V), np.array(F, dtype=np.int64)


def write_obj(path, V, F):
    with open(path, 'w') as fh:
        fh.write(''.join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in V.tolist()))
        fh.write(''.join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F.tolist()))


def region_vertices(case, V):
    r = json.load(open(os.path.join(case, 'region.json')))
    if 'vertices' in r:
        return np.array(r['vertices'], dtype=np.int64)
    c = np.array(r['sphere']['center'])
    return np.flatnonzero(np.linalg.norm(V - c, axis=1) < r['sphere']['radius'])


def fixed_ring_movable(V, F, region):
    """Sheen's movable set: region vertices three or more edges from the outside, off the mesh boundary."""
    n = len(V)
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(E, axis=1)
    u, counts = np.unique(key, axis=0, return_counts=True)
    boundary = np.zeros(n, bool)
    boundary[u[counts == 1].ravel()] = True
    G = coo_matrix((np.ones(2 * len(u)), (np.concatenate([u[:, 0], u[:, 1]]), np.concatenate([u[:, 1], u[:, 0]]))),
                   shape=(n, n)).tocsr()
    inside = np.zeros(n, bool)
    inside[region] = True
    depth = dijkstra(G, indices=np.flatnonzero(~inside), min_only=True, unweighted=True)
    return np.flatnonzero(inside & (depth >= 3) & ~boundary)


def score(case, faired):
    j = lambda n: os.path.join(case, n)
    out = subprocess.run([sys.executable, HLEVAL, 'compare', '--input', j('dented.obj'), '--faired', faired,
                          '--truth', j('clean.obj'), '--region', j('region.json'), '--light', j('light.json'), '--json'],
                         capture_output=True, text=True)
    if out.returncode != 0:
        return {'error': out.stderr.strip()[-200:]}
    return json.loads(out.stdout)


def run_case(case, sheen, cgal, tmp):
    name = os.path.basename(case.rstrip('/'))
    j = lambda n: os.path.join(case, n)
    meta = json.load(open(j('meta.json'))) if os.path.exists(j('meta.json')) else {'split': 'tune'}
    row = {'case': name, 'split': meta.get('split', 'tune'), 'meta': meta}
    base = [sheen, 'fair', j('dented.obj'), '--region', j('region.json'), '--light', j('light.json')]
    variants = {'default': [], 'free': ['--free-border'], 'bilaplacian': ['--method', 'bilaplacian']}
    for key, extra in variants.items():
        out = os.path.join(tmp, f'{name}-{key}.obj')
        report = os.path.join(tmp, f'{name}-{key}.json')
        p = subprocess.run(base + ['--out', out, '--report', report] + extra, capture_output=True, text=True)
        if p.returncode != 0:
            row[key] = {'error': p.stderr.strip().splitlines()[-1] if p.stderr.strip() else 'failed'}
            continue
        row[key] = score(case, out)
        rep = json.load(open(report))
        row[key]['targets'] = rep['params'].get('target_mode')
        choice = rep.get('target_choice')
        if choice:
            row[key]['chosen'] = choice['chosen']
            row[key]['do_no_harm'] = choice['do_no_harm']
            row[key]['candidates'] = {c['name']: c['validation_error'] for c in choice['candidates']}
        row[key]['seconds'] = rep['times']['total']
    V, F = read_obj(j('dented.obj'))
    Vc, _ = read_obj(j('clean.obj'))
    region = region_vertices(case, V)
    if cgal:
        rtxt = os.path.join(tmp, f'{name}-region.txt')
        with open(rtxt, 'w') as fh:
            fh.write(' '.join(str(v) for v in region))
        out = os.path.join(tmp, f'{name}-cgal.obj')
        p = subprocess.run([cgal, j('dented.obj'), out, '--vertices', rtxt, '--continuity', '1'],
                           capture_output=True, text=True)
        row['cgal'] = score(case, out) if p.returncode == 0 else {'error': p.stderr.strip()[-200:]}
    movable = fixed_ring_movable(V, F, region)
    oracle = V.copy()
    oracle[movable] = Vc[movable]
    out = os.path.join(tmp, f'{name}-oracle.obj')
    write_obj(out, oracle, F)
    row['oracle'] = score(case, out)
    return row


def ratio(r):
    return r.get('dev_rms_ratio') if isinstance(r, dict) else None


def fmt(x):
    return '—' if x is None else f'{x:.3f}'


def table(rows, split):
    rows = [r for r in rows if r['split'] == split]
    if not rows:
        return ''
    lines = [f'### {split} half ({len(rows)} cases)', '',
             '| case | input RMS (s) | default | free border | restricted bi-Laplacian | CGAL | oracle (fixed rings) | default / CGAL | free / CGAL | default targets | default goal | free goal | flips (default, free, CGAL) |',
             '|---|---:|---:|---:|---:|---:|---:|---:|---:|---|:---:|:---:|---:|']
    met_default = met_free = 0
    free_over_cgal = []
    for r in rows:
        d, f, b, c, o = (ratio(r.get(k, {})) for k in ('default', 'free', 'bilaplacian', 'cgal', 'oracle'))
        inp = r.get('oracle', {}).get('input', {}).get('dev_rms_over_s')
        goal_d = d is not None and d <= 1.0 and (c is None or o is None or d <= max(c, 1.1 * o) + 1e-12)
        goal_f = f is not None and f <= 1.0 and (c is None or f <= c + 1e-12)
        met_default += goal_d
        met_free += goal_f
        if f is not None and c:
            free_over_cgal.append(f / c)
        flips = ', '.join(str(r.get(k, {}).get('flipped_faces', '—')) for k in ('default', 'free', 'cgal'))
        targets = r.get('default', {}).get('targets', r.get('default', {}).get('error', '—'))
        if r.get('default', {}).get('do_no_harm'):
            targets += ' (do no harm)'
        lines.append(f"| {r['case']} | {fmt(inp)} | {fmt(d)} | {fmt(f)} | {fmt(b)} | {fmt(c)} | {fmt(o)} | "
                     f"{fmt(d / c if d is not None and c else None)} | {fmt(f / c if f is not None and c else None)} | "
                     f"{targets} | {'met' if goal_d else 'missed'} | {'met' if goal_f else 'missed'} | {flips} |")
    med = statistics.median(free_over_cgal) if free_over_cgal else None
    lines += ['', f'Default goal (≤ max(CGAL, 1.1 × oracle), ≤ 1): met on {met_default} of {len(rows)}. '
                  f'Free-border goal (≤ CGAL, ≤ 1): met on {met_free} of {len(rows)}; median free / CGAL {fmt(med)}.', '']
    return '\n'.join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('cases', nargs='+')
    ap.add_argument('--sheen', default=os.path.join(HERE, '..', 'target', 'release', 'sheen'))
    ap.add_argument('--cgal', default=os.path.join(HERE, '..', 'target', 'anchors', 'cgal_fair'))
    ap.add_argument('--json')
    ap.add_argument('--jobs', type=int, default=2)
    args = ap.parse_args()
    cgal = args.cgal if os.path.exists(args.cgal) else None
    with tempfile.TemporaryDirectory() as tmp:
        with ThreadPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(lambda c: run_case(c, args.sheen, cgal, tmp), sorted(args.cases)))
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(rows, fh, indent=1)
    print(table(rows, 'tune'))
    print(table(rows, 'check'))


if __name__ == '__main__':
    main()
