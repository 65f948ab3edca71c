#!/usr/bin/env python3
"""package_mesh_sweep.py -- run sheen on every mesh file the fetched Debian packages ship.

Usage:
  python3 scripts/package_mesh_sweep.py SHEEN_BINARY DEBS_DIR WORK_DIR [--timeout S] [--limit N]

DEBS_DIR holds the .deb files scripts/fetch_real_meshes.sh keeps (OUT_DIR/debs). Every .off, .obj, .stl,
.ply, .gltf and .glb file in them (inside the tarballs libcgal-demo ships, and gzipped ones) is unpacked
into WORK_DIR, and each is run through what a user does with a mesh:

  sheen info MESH --json
  sheen inspect MESH --light L --grazing 15 --suggest R      (L: an array over the mesh, R: the suggestion)
  sheen fair MESH --light L --region R --out O               (R, or a ball at the mesh's centre)
  sheen fair MESH --light L --region R --free-border --out O
  sheen lines MESH --light L --grazing 15 --out X.svg        (and without the cut-off, to JSON)
  sheen info MESH --weld EPS --curvature C.ply              (EPS: the tolerance info proposes)

A run may refuse its input (exit 1, a message starting with "sheen: error:"): a point cloud, a region
with nothing to move. What the sweep reports as broken is anything else: a panic (exit 101), a signal, a
timeout, an exit 1 without the error line, or an output file written by a run that failed. Prints one
line per broken run and a summary; exits 1 if any run broke.

Not a quality benchmark: the light and the regions are generic (the array's plane tilted off the bounding
box's diagonal, thirty spacings across the box), chosen only so that every code path runs on meshes
nobody generated for it. Session 32 found with it the node-budget error of `sheen fair` on man.off
(tests/real_meshes.rs).
"""
import argparse
import glob
import gzip
import hashlib
import json
import math
import os
import subprocess
import sys
import tarfile

MESH_EXTENSIONS = ('.off', '.obj', '.stl', '.ply', '.gltf', '.glb')


def unpack(debs, work):
    """Every mesh file of the packages in `debs`, written under `work/meshes`; returns their paths."""
    root = os.path.join(work, 'extracted')
    out = os.path.join(work, 'meshes')
    os.makedirs(root, exist_ok=True)
    os.makedirs(out, exist_ok=True)
    for deb in sorted(glob.glob(os.path.join(debs, '*.deb'))):
        subprocess.run(['dpkg-deb', '-x', deb, root], check=True)
    found = []

    def keep(name, data):
        digest = hashlib.sha256(name.encode()).hexdigest()[:8]
        path = os.path.join(out, f'{digest}-{os.path.basename(name)}')
        with open(path, 'wb') as fh:
            fh.write(data)
        found.append(path)

    for dirpath, _, files in os.walk(root):
        for f in sorted(files):
            full = os.path.join(dirpath, f)
            low = f.lower()
            if low.endswith(MESH_EXTENSIONS):
                keep(full, open(full, 'rb').read())
            elif low.endswith(tuple(e + '.gz' for e in MESH_EXTENSIONS)):
                keep(full[:-3], gzip.open(full).read())
            elif low.endswith(('.tar.gz', '.tgz')):
                with tarfile.open(full) as tar:
                    for member in tar.getmembers():
                        if member.isfile() and member.name.lower().endswith(MESH_EXTENSIONS):
                            keep(full + '::' + member.name, tar.extractfile(member).read())
    return sorted(found)


def run(args, timeout):
    """(exit code or 'timeout', stdout, stderr) of one sheen run."""
    try:
        p = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired:
        return 'timeout', '', ''


def broken(code, stderr, out_file=None):
    """Why a run counts as broken, or None."""
    if code == 0:
        return None
    if code == 'timeout':
        return 'timed out'
    if code == 1 and 'sheen: error:' in stderr:
        if out_file and os.path.exists(out_file):
            return 'failed but wrote its output'
        return None
    last = stderr.strip().splitlines()[-1] if stderr.strip() else ''
    return f'exit {code}: {last[:200]}'


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('sheen')
    ap.add_argument('debs')
    ap.add_argument('work')
    ap.add_argument('--timeout', type=float, default=300)
    ap.add_argument('--limit', type=int, default=0, help='at most this many meshes (0: all)')
    args = ap.parse_args()
    meshes = unpack(args.debs, args.work)
    if args.limit:
        meshes = meshes[: args.limit]
    problems, runs = [], 0
    for k, mesh in enumerate(meshes):
        case = os.path.join(args.work, 'runs', f'{k:04d}')
        os.makedirs(case, exist_ok=True)
        code, stdout, err = run([args.sheen, 'info', mesh, '--json'], args.timeout)
        runs += 1
        why = broken(code, err)
        if why:
            problems.append(f'{mesh}: info: {why}')
        if code != 0:
            continue
        info = json.loads(stdout)
        lo, hi = info['bounding_box']['min'], info['bounding_box']['max']
        centre = [(a + b) / 2 for a, b in zip(lo, hi)]
        diag = math.dist(lo, hi)
        if not diag > 0:
            continue
        normal = [0.3, 0.5, 0.81]
        length = math.sqrt(sum(x * x for x in normal))
        normal = [x / length for x in normal]
        direction = [1.0, -1.0, 0.0]
        d = sum(a * b for a, b in zip(direction, normal))
        direction = [direction[i] - d * normal[i] for i in range(3)]
        length = math.sqrt(sum(x * x for x in direction))
        direction = [x / length for x in direction]
        light = os.path.join(case, 'light.json')
        json.dump({'origin': [centre[i] + normal[i] * diag for i in range(3)], 'plane_normal': normal,
                   'direction': direction, 'spacing': diag / 30}, open(light, 'w'))
        ball = os.path.join(case, 'ball.json')
        json.dump({'sphere': {'center': centre, 'radius': 0.08 * diag}}, open(ball, 'w'))
        suggestion = os.path.join(case, 'suggested.json')
        code, _, err = run([args.sheen, 'inspect', mesh, '--light', light, '--grazing', '15', '--suggest', suggestion],
                        args.timeout)
        runs += 1
        why = broken(code, err, None)
        if why:
            problems.append(f'{mesh}: inspect: {why}')
        region = suggestion if code == 0 and os.path.exists(suggestion) else ball
        for extra in ([], ['--free-border']):
            out = os.path.join(case, 'free.obj' if extra else 'default.obj')
            code, _, err = run([args.sheen, 'fair', mesh, '--light', light, '--region', region, '--out', out] + extra,
                            args.timeout)
            runs += 1
            why = broken(code, err, out)
            if why:
                problems.append(f'{mesh}: fair {" ".join(extra)} ({os.path.basename(region)}): {why}')
        for extra, name in ((['--grazing', '15'], 'lines.svg'), ([], 'lines.json')):
            out = os.path.join(case, name)
            code, _, err = run([args.sheen, 'lines', mesh, '--light', light, '--out', out] + extra, args.timeout)
            runs += 1
            why = broken(code, err, out)
            if why:
                problems.append(f'{mesh}: lines {" ".join(extra)}: {why}')
            if os.path.exists(out):
                os.remove(out)
        curvature = os.path.join(case, 'curvature.ply')
        weld = info.get('proposed_weld_tolerance') or 0.0
        weld_args = ['--weld', repr(weld)] if weld > 0 else []
        code, _, err = run([args.sheen, 'info', mesh, '--curvature', curvature] + weld_args, args.timeout)
        runs += 1
        why = broken(code, err, curvature)
        if why:
            problems.append(f'{mesh}: info --curvature {" ".join(weld_args)}: {why}')
        for name in ('default.obj', 'free.obj', 'curvature.ply'):
            if os.path.exists(os.path.join(case, name)):
                os.remove(os.path.join(case, name))
        print(f'{k + 1}/{len(meshes)} {os.path.basename(mesh)}', file=sys.stderr)
    for p in problems:
        print(p)
    print(f'{len(meshes)} meshes, {runs} runs, {len(problems)} broken')
    sys.exit(1 if problems else 0)


if __name__ == '__main__':
    main()
