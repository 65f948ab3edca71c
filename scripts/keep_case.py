#!/usr/bin/env python3
"""keep_case.py -- keep one real-mesh case of make_real_cases.py for a regression test.

Usage:
  python3 scripts/keep_case.py CASE_DIR OUT.json --test NAME [--about TEXT]

A case of scripts/make_real_cases.py holds the whole real mesh twice (clean.obj, dented.obj); the mesh
itself comes back with scripts/fetch_real_meshes.sh. So a kept case stores only what the fetched mesh
does not give: the region's vertices on the clean mesh (tests/real_meshes.rs finds them in the fetched
mesh by their exact positions) and on the dented one, the light, and the case's provenance (mesh,
package, version, seed). tests/real_meshes.rs::kept_case reads it.
"""
import argparse
import json
import os


def obj_vertices(path):
    with open(path) as fh:
        return [[float(t) for t in line.split()[1:4]] for line in fh if line.startswith('v ')]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('case_dir')
    ap.add_argument('out')
    ap.add_argument('--test', required=True, help='the regression test that reads the kept case')
    ap.add_argument('--about', default='', help='what the case shows, for the "about" field')
    args = ap.parse_args()
    meta = json.load(open(os.path.join(args.case_dir, 'meta.json')))
    region = json.load(open(os.path.join(args.case_dir, 'region.json')))['vertices']
    light = json.load(open(os.path.join(args.case_dir, 'light.json')))
    clean = obj_vertices(os.path.join(args.case_dir, 'clean.obj'))
    dented = obj_vertices(os.path.join(args.case_dir, 'dented.obj'))
    about = (f"The real-mesh case {meta['case']} of scripts/make_real_cases.py ({meta['split']})"
             f"{', ' + args.about if args.about else ''}, kept for the regression test {args.test}: the region's "
             "vertices on the clean mesh and on the dented one (every other vertex is the clean mesh's), and "
             "the light.")
    kept = {
        'about': about,
        'mesh': meta['mesh'],
        'package': meta['package'],
        'version': meta['version'],
        'seed': meta['seed'],
        'region_clean': [clean[v] for v in region],
        'region_dented': [dented[v] for v in region],
        'light': {k: light[k] for k in ('origin', 'plane_normal', 'direction', 'spacing')},
    }
    with open(args.out, 'w') as fh:
        json.dump(kept, fh, separators=(', ', ': '))
        fh.write('\n')


if __name__ == '__main__':
    main()
