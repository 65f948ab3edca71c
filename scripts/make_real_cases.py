#!/usr/bin/env python3
"""make_real_cases.py -- fairing benchmark cases built from real tessellated and scanned meshes.

Usage:
  python3 scripts/make_real_cases.py MESH_DIR OUT_DIR [--only NAME ...]

MESH_DIR is what scripts/fetch_real_meshes.sh writes (the meshes and SOURCES.tsv, which names each mesh's
Debian package and version). Every case of CASES below is written to OUT_DIR/<case>/ in the layout of
../shared/bench/make_dent.py, so `sheen bench quality --case-dir OUT_DIR/*` and ../shared/tools/hleval.py
read them:

  clean.obj    the real mesh, exactly welded, as OBJ (shortest round-trip floats)
  dented.obj   the same vertices and faces with a defect pushed along the vertex normals
  region.json  {"vertices": [...]}: the connected part of a ball around the site (so the far side of a thin
               part is never in it)
  light.json   a light array above the site, its plane tilted off the local normal
  meta.json    the case: mesh, package, version, seed, site, defect, the tune/check split, and the defect's
               measured size (RMS line displacement in spacings, from hleval.py)

Sites, sizes, tilts and the amplitude's random parts come from one seed per case (recorded). The amplitude
is scaled so the defective lines move by the case's target RMS (in spacings), measured with
../shared/tools/hleval.py, so "shallow" and "deep" mean the same on every mesh.

The split is fixed here, before any constant is calibrated: every case names its half. Tune on "tune",
report "check" apart. `--fresh OFFSET` draws the same kinds of case again with every seed shifted by
OFFSET (split "fresh"): cases that no earlier choice has seen, for checking the guarantees on new sites.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

HERE = os.path.dirname(os.path.abspath(__file__))
HLEVAL = os.path.join(HERE, '..', '..', 'shared', 'tools', 'hleval.py')

# name, mesh, split, seed, site kind, region radius (mean edge lengths), defect, target RMS (spacings), tilt (deg)
CASES = [
    ('fandisk-face', 'fandisk.off', 'tune', 11, 'smooth', 9, 'gauss', 0.3, 15),
    ('fandisk-crease', 'fandisk.off', 'check', 12, 'near-crease', 8, 'gauss', 0.3, 25),
    ('fandisk-shallow', 'fandisk.off', 'tune', 13, 'smooth', 8, 'gauss', 0.06, 10),
    ('anchor-thin-triangles', 'anchor.off', 'check', 21, 'smooth', 4, 'gauss', 0.3, 20),
    ('anchor-crease', 'anchor.off', 'tune', 22, 'near-crease', 4, 'gauss', 0.4, 10),
    ('blade-face', 'blade.off', 'tune', 31, 'smooth', 10, 'gauss', 0.3, 15),
    ('blade-scratch', 'blade.off', 'check', 32, 'smooth', 12, 'scratch', 0.4, 30),
    ('blade-edge', 'blade.off', 'check', 33, 'near-boundary', 8, 'gauss', 0.3, 10),
    ('shark-hole', 'mech-holes-shark.off', 'tune', 41, 'near-boundary', 8, 'gauss', 0.3, 15),
    ('shark-face', 'mech-holes-shark.off', 'check', 42, 'smooth', 8, 'ripple', 0.5, 20),
    ('hull-side', 'dtc-hull.stl', 'tune', 51, 'smooth', 12, 'gauss', 0.3, 20),
    ('hull-large', 'dtc-hull.stl', 'check', 52, 'smooth', 25, 'gauss', 0.5, 15),
    ('hull-bow', 'dtc-hull.stl', 'tune', 53, 'curved', 10, 'gauss', 0.3, 30),
    ('hull-shallow', 'dtc-hull.stl', 'check', 54, 'smooth', 12, 'gauss', 0.05, 10),
    ('bullet-body', 'bullet.stl', 'tune', 61, 'smooth', 10, 'gauss', 0.3, 20),
    ('bullet-nose', 'bullet.stl', 'check', 62, 'curved', 8, 'gauss', 0.3, 15),
    ('bullet-scratch', 'bullet.stl', 'check', 63, 'smooth', 12, 'scratch', 0.6, 25),
    ('flange-face', 'flange.stl', 'tune', 71, 'smooth', 6, 'gauss', 0.3, 15),
    ('flange-crease', 'flange.stl', 'check', 72, 'near-crease', 6, 'gauss', 0.3, 20),
    ('helmet-cap', 'helmet.obj', 'tune', 81, 'curved', 10, 'gauss', 0.3, 15),
    ('helmet-deep', 'helmet.obj', 'check', 82, 'curved', 10, 'gauss', 1.2, 20),
    ('helmet-rim', 'helmet.obj', 'tune', 83, 'near-boundary', 8, 'gauss', 0.3, 25),
    ('propeller-face', 'propeller-tip.obj', 'tune', 91, 'smooth', 10, 'gauss', 0.3, 15),
    ('propeller-shallow', 'propeller-tip.obj', 'check', 92, 'smooth', 10, 'gauss', 0.05, 20),
    ('bunny-back', 'bunny.off', 'tune', 101, 'curved', 14, 'ripple', 0.5, 20),
    ('bunny-large', 'bunny.off', 'check', 102, 'curved', 22, 'gauss', 0.4, 15),
    ('armadillo-leg', 'armadillo.off', 'check', 111, 'curved', 10, 'gauss', 0.3, 20),
    ('aneurysm-vessel', 'aneurysm.stl', 'tune', 121, 'curved', 10, 'gauss', 0.3, 15),
    ('aneurysm-end', 'aneurysm.stl', 'check', 122, 'near-boundary', 8, 'scratch', 0.4, 20),
    ('wigley-side', 'wigley-hull.stl', 'tune', 131, 'smooth', 10, 'gauss', 0.3, 25),
    ('wigley-deep', 'wigley-hull.stl', 'check', 132, 'smooth', 10, 'gauss', 1.0, 10),
]

# Each case's amplitude, as the measurement below gave it on 2026-12-18 (session 17; numpy 2.4.6, scipy 1.17.1,
# ../shared/tools/hleval.py of that day). The measurement depends on hleval.py's numerics: regenerated on
# another machine, 9 of the 31 cases came out with another amplitude than earlier sessions' had. The cases
# of BENCHMARKS.md from session 17 on are these; --remeasure scales them afresh.
AMPLITUDES = {
    'anchor-crease': 0.002519590129478436,
    'anchor-thin-triangles': 0.017814130442376917,
    'aneurysm-end': 0.16204136070131214,
    'aneurysm-vessel': 0.014248822010794299,
    'armadillo-leg': 0.024289434349572005,
    'blade-edge': 0.0034407522976902553,
    'blade-face': 0.013267215884062128,
    'blade-scratch': 0.005335671505683344,
    'bullet-body': 0.0008122595387498044,
    'bullet-nose': 0.002522557005769125,
    'bullet-scratch': 0.0005595423056605519,
    'bunny-back': 0.0017570319797488708,
    'bunny-large': 0.000373168834185495,
    'fandisk-crease': 0.004045681365979884,
    'fandisk-face': 0.004857410998089803,
    'fandisk-shallow': 0.0007522468164698303,
    'flange-crease': 0.00036395969697782606,
    'flange-face': 0.0001522990049452605,
    'helmet-cap': 3.136550042938435e-05,
    'helmet-deep': 0.0002096955563077619,
    'helmet-rim': 9.779485138030779e-05,
    'hull-bow': 0.014210566331952217,
    'hull-large': 0.1437706313416362,
    'hull-shallow': 0.0038127945980629316,
    'hull-side': 0.004802343062224918,
    'propeller-face': 0.00025363717558380387,
    'propeller-shallow': 2.011665132775693e-06,
    'shark-face': 0.15942792452488153,
    'shark-hole': 0.0013390870709623394,
    'wigley-deep': 0.004561478192530203,
    'wigley-side': 0.006600857271905176,
}

SHARP_DEGREES = 40.0
# Lines of the light array across a region.
LINES_ACROSS = 12.0


def load(path):
    """Vertices and triangles of an OFF, OBJ or ASCII STL file, STL soups welded by exact position."""
    V, F = [], []
    if path.endswith('.off'):
        toks = []
        with open(path) as fh:
            for line in fh:
                line = line.split('#')[0].strip()
                if line:
                    toks.extend(line.split())
        nv, nf = int(toks[1]), int(toks[2])
        k = 4
        for _ in range(nv):
            V.append([float(t) for t in toks[k:k + 3]])
            k += 3
        for _ in range(nf):
            n = int(toks[k])
            idx = [int(t) for t in toks[k + 1:k + 1 + n]]
            k += 1 + n
            for j in range(1, n - 1):
                F.append([idx[0], idx[j], idx[j + 1]])
    elif path.endswith('.obj'):
        with open(path) as fh:
            for line in fh:
                if line.startswith('v '):
                    V.append([float(t) for t in line.split()[1:4]])
                elif line.startswith('f '):
                    idx = [int(t.split('/')[0]) for t in line.split()[1:]]
                    idx = [i - 1 if i > 0 else len(V) + i for i in idx]
                    for j in range(1, len(idx) - 1):
                        F.append([idx[0], idx[j], idx[j + 1]])
    else:
        corners = []
        with open(path) as fh:
            for line in fh:
                t = line.split()
                if t and t[0] == 'vertex':
                    corners.append([float(x) for x in t[1:4]])
        corners = np.array(corners)
        V, inverse = np.unique(corners, axis=0, return_inverse=True)
        F = inverse.reshape(-1, 3)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    # Drop degenerate index triples, duplicated faces and unused vertices.
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    _, first = np.unique(np.sort(F, axis=1), axis=0, return_index=True)
    F = F[np.sort(first)]
    used = np.unique(F)
    remap = -np.ones(len(V), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return V[used], remap[F]


def normals(V, F):
    c = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], c)
    n = np.linalg.norm(N, axis=1)
    return N / np.maximum(n, 1e-300)[:, None], c


def edges_of(F):
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    tri = np.concatenate([np.arange(len(F))] * 3)
    key = np.sort(E, axis=1)
    return key, tri


def graph(V, F):
    key, _ = edges_of(F)
    u = np.unique(key, axis=0)
    w = np.linalg.norm(V[u[:, 0]] - V[u[:, 1]], axis=1)
    n = len(V)
    return coo_matrix((np.concatenate([w, w]), (np.concatenate([u[:, 0], u[:, 1]]), np.concatenate([u[:, 1], u[:, 0]]))), shape=(n, n)).tocsr(), w.mean()


def feature_vertices(V, F, face_cross):
    """Vertices on a sharp edge (dihedral above SHARP_DEGREES) and on the mesh boundary."""
    key, tri = edges_of(F)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, tri = key[order], tri[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    sharp = np.zeros(len(V), bool)
    boundary = np.zeros(len(V), bool)
    fn = face_cross / np.maximum(np.linalg.norm(face_cross, axis=1), 1e-300)[:, None]
    i = 0
    while i < len(key):
        j = i + 1
        while j < len(key) and same[j - 1]:
            j += 1
        if j - i == 1:
            boundary[key[i]] = True
        elif j - i == 2:
            if np.dot(fn[tri[i]], fn[tri[i + 1]]) < math.cos(math.radians(SHARP_DEGREES)):
                sharp[key[i]] = True
        i = j
    return sharp, boundary


def pick_site(V, F, G, mean_edge, kind, radius, rng, N):
    _, face_cross = normals(V, F)
    sharp, boundary = feature_vertices(V, F, face_cross)
    feature = sharp | boundary
    fd = dijkstra(G, indices=np.flatnonzero(feature), min_only=True) if feature.any() else np.full(len(V), np.inf)
    reach = radius * mean_edge
    if kind == 'smooth' or kind == 'curved':
        ok = fd > 3.0 * reach
        if kind == 'curved':
            # Prefer strongly curved places: normal variation over the neighbourhood.
            pass
    elif kind == 'near-crease':
        sd = dijkstra(G, indices=np.flatnonzero(sharp), min_only=True) if sharp.any() else np.full(len(V), np.inf)
        bd = dijkstra(G, indices=np.flatnonzero(boundary), min_only=True) if boundary.any() else np.full(len(V), np.inf)
        ok = (sd > 1.3 * reach) & (sd < 2.2 * reach) & (bd > 3.0 * reach)
    else:  # near-boundary
        bd = dijkstra(G, indices=np.flatnonzero(boundary), min_only=True) if boundary.any() else np.full(len(V), np.inf)
        sd = dijkstra(G, indices=np.flatnonzero(sharp), min_only=True) if sharp.any() else np.full(len(V), np.inf)
        ok = (bd > 1.3 * reach) & (bd < 2.2 * reach) & (sd > 2.0 * reach)
    cand = np.flatnonzero(ok)
    if len(cand) == 0:
        cand = np.argsort(-fd)[:max(1, len(V) // 20)]
    if kind == 'curved':
        # Among the candidates, the third with the largest spread of normals within the region.
        sample = rng.choice(cand, size=min(len(cand), 200), replace=False)
        spread = []
        for v in sample:
            d = dijkstra(G, indices=v, limit=reach)
            near = np.flatnonzero(np.isfinite(d))
            spread.append(1.0 - np.linalg.norm(N[near].mean(0)))
        order = np.argsort(spread)[::-1]
        cand = sample[order[:max(1, len(order) // 3)]]
    return int(rng.choice(cand))


def make_case(spec, mesh_dir, out_dir, sources, remeasure=False):
    name, mesh_name, split, seed, kind, radius, defect, target_rms, tilt = spec
    rng = np.random.default_rng(seed)
    V, F = load(os.path.join(mesh_dir, mesh_name))
    N, _ = normals(V, F)
    G, mean_edge = graph(V, F)
    site = pick_site(V, F, G, mean_edge, kind, radius, rng, N)
    reach = radius * mean_edge
    # Region: the vertices within `reach` along the surface (graph distance), so a thin part's far side
    # and other sheets that only pass near are never in it.
    d = dijkstra(G, indices=site, limit=reach)
    region = np.flatnonzero(np.isfinite(d))
    n0 = N[site]
    # Local frame and the defect's profile (distance along the surface, and for a scratch an axis).
    a = np.cross(n0, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 0.3:
        a = np.cross(n0, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n0, a)
    theta = rng.uniform(0, math.pi)
    u_axis = math.cos(theta) * a + math.sin(theta) * b
    v_axis = np.cross(n0, u_axis)
    rho = reach / 2.2
    r = np.where(np.isfinite(d), d, np.inf)
    rel = V - V[site]
    if defect == 'gauss':
        profile = -np.exp(-(r / rho) ** 2)
    elif defect == 'ripple':
        profile = np.sin(3 * math.pi * r / rho) * np.exp(-(r / rho) ** 2)
    else:  # scratch: long along u, narrow across
        pu, pv = rel @ u_axis, rel @ v_axis
        profile = -np.exp(-(pu / rho) ** 2 - (pv / (0.25 * rho)) ** 2) * np.isfinite(r)
    profile[~np.isfinite(r)] = 0.0
    profile[np.abs(profile) < 1e-12] = 0.0
    # Light: above the site, plane tilted off the local normal, sources in a random direction.
    axis = math.cos(rng.uniform(0, 2 * math.pi)) * a + math.sin(rng.uniform(0, 2 * math.pi)) * b
    axis /= np.linalg.norm(axis)
    t = math.radians(tilt)
    z = n0 * math.cos(t) + np.cross(axis, n0) * math.sin(t)
    z /= np.linalg.norm(z)
    h_dir = np.cross(z, [0.3, 0.7, 0.1])
    phi = rng.uniform(0, math.pi)
    h_dir /= np.linalg.norm(h_dir)
    h_dir = math.cos(phi) * h_dir + math.sin(phi) * np.cross(z, h_dir)
    origin = V[site] + 2.0 * reach * n0
    # Spacing: about LINES_ACROSS lines over the region, whatever the part's curvature there (eq. 1's
    # highlight distance over the region's vertices).
    zn = N[region] @ z
    dist = (np.cross(V[region] - origin, h_dir) * N[region]).sum(1) / np.where(np.abs(zn) > 1e-6, zn, np.nan)
    dist = dist[np.isfinite(dist)]
    spread = np.percentile(dist, 95) - np.percentile(dist, 5) if len(dist) else reach
    spacing = float(spread / LINES_ACROSS) if spread > 0 else reach / 4.0
    light = {'origin': origin.tolist(), 'plane_normal': z.tolist(), 'direction': h_dir.tolist(),
             'spacing': spacing}
    case_dir = os.path.join(out_dir, name)
    os.makedirs(case_dir, exist_ok=True)
    write_obj(os.path.join(case_dir, 'clean.obj'), V, F)
    with open(os.path.join(case_dir, 'region.json'), 'w') as fh:
        json.dump({'vertices': [int(v) for v in region]}, fh)
    with open(os.path.join(case_dir, 'light.json'), 'w') as fh:
        json.dump(light, fh)
    # Amplitude: measured at a small first guess, where the line displacement is linear in it, and scaled
    # to target_rms (one evaluation per case; `measured_rms_spacings` is the figure at the small guess,
    # scaled the same way, so it is an estimate; the benchmark reports the defective input's own value), or
    # taken from AMPLITUDES, so that a regeneration gives the same cases.
    if name in AMPLITUDES and not remeasure:
        amplitude, measured, amplitude_source = AMPLITUDES[name], target_rms, 'pinned'
    else:
        amplitude, amplitude_source = 0.002 * reach, 'measured'
        write_obj(os.path.join(case_dir, 'dented.obj'), V + (amplitude * profile)[:, None] * N, F)
        measured = input_rms(case_dir)
        if measured:
            amplitude *= target_rms / measured
            measured = target_rms
    write_obj(os.path.join(case_dir, 'dented.obj'), V + (amplitude * profile)[:, None] * N, F)
    src = sources.get(mesh_name, {})
    meta = {'case': name, 'mesh': mesh_name, 'package': src.get('package'), 'version': src.get('version'),
            'path_in_package': src.get('path'), 'split': split, 'seed': seed, 'site_kind': kind, 'site': site,
            'region_radius_edges': radius, 'region_vertices': int(len(region)), 'defect': defect,
            'amplitude': amplitude, 'amplitude_source': amplitude_source, 'target_rms_spacings': target_rms, 'measured_rms_spacings': measured,
            'tilt_degrees': tilt, 'vertices': int(len(V)), 'triangles': int(len(F)), 'mean_edge': mean_edge}
    with open(os.path.join(case_dir, 'meta.json'), 'w') as fh:
        json.dump(meta, fh, indent=1)
    print(f"{name}: {len(V)} vertices, region {len(region)}, defect RMS {measured} s (target {target_rms})",
          file=sys.stderr)


def input_rms(case_dir):
    j = lambda n: os.path.join(case_dir, n)
    out = subprocess.run([sys.executable, HLEVAL, 'compare', '--input', j('dented.obj'), '--faired', j('dented.obj'),
                          '--truth', j('clean.obj'), '--region', j('region.json'), '--light', j('light.json'), '--json'],
                         capture_output=True, text=True)
    if out.returncode != 0:
        return None
    return json.loads(out.stdout)['input']['dev_rms_over_s']


def write_obj(path, V, F):
    with open(path, 'w') as fh:
        fh.write(''.join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in V.tolist()))
        fh.write(''.join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F.tolist()))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('mesh_dir')
    ap.add_argument('out_dir')
    ap.add_argument('--only', nargs='*')
    ap.add_argument('--remeasure', action='store_true',
                    help="scale each defect afresh with hleval.py instead of using the pinned AMPLITUDES")
    ap.add_argument('--fresh', type=int, metavar='OFFSET',
                    help="a draw no constant was calibrated on: every case's seed plus OFFSET (new sites, "
                         "tilts and directions of the same kinds), named <case>-f<OFFSET>, split 'fresh', "
                         "amplitudes measured afresh")
    args = ap.parse_args()
    sources = {}
    tsv = os.path.join(args.mesh_dir, 'SOURCES.tsv')
    if os.path.exists(tsv):
        with open(tsv) as fh:
            for line in fh:
                parts = line.rstrip('\n').split('\t')
                if len(parts) >= 4 and parts[0] != 'name':
                    sources[parts[0]] = {'package': parts[1], 'version': parts[2], 'path': parts[3]}
    for spec in CASES:
        if args.only and spec[0] not in args.only:
            continue
        if args.fresh is not None:
            name, mesh, _, seed, *rest = spec
            spec = (f"{name}-f{args.fresh}", mesh, 'fresh', seed + args.fresh, *rest)
        make_case(spec, args.mesh_dir, args.out_dir, sources, args.remeasure)


if __name__ == '__main__':
    main()
