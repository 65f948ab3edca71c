#!/usr/bin/env python3
"""The irregularity finder on the real-mesh cases (issue 17), per half (tune / check).

For every case directory made by scripts/make_real_cases.py (clean.obj, dented.obj, light.json,
region.json, meta.json) it runs `sheen inspect` on the clean and on the dented mesh with the case's light
array, and reports per half:

- false spots per clean mesh: spots of the clean mesh farther than 8 mean edge lengths from a sharp edge
  (dihedral angle above --sharp degrees) or the mesh boundary (the goal: none);
- all spots per clean mesh, for reference;
- hits: the fraction of defects whose lines move by at least 0.05 spacings (RMS) whose worst spot lies on
  the defect (within 1.5 region radii of the dented site);
- coverage: the mean fraction of the defect's region that `--suggest` covers.

Usage: scripts/finder_bench.py SHEEN CASE_DIR... [--threshold T] [--grazing DEG] [--sharp DEG] [--json OUT]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np


def load_obj(path):
    """Vertices and triangles of an OBJ (fans for polygons)."""
    v, f = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
                for k in range(1, len(idx) - 1):
                    f.append((idx[0], idx[k], idx[k + 1]))
    return np.array(v), np.array(f, dtype=np.int64)


def feature_points(v, f, sharp_degrees):
    """Positions of the vertices on the boundary or on a sharp edge, and the mean edge length."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1)
    n = n / np.maximum(length, 1e-300)[:, None]
    edges = {}
    for t, tri in enumerate(f):
        for k in range(3):
            a, b = int(tri[k]), int(tri[(k + 1) % 3])
            edges.setdefault((min(a, b), max(a, b)), []).append(t)
    cos_limit = math.cos(math.radians(sharp_degrees))
    feature = set()
    total, count = 0.0, 0
    for (a, b), ts in edges.items():
        total += np.linalg.norm(v[a] - v[b])
        count += 1
        if len(ts) != 2 or np.dot(n[ts[0]], n[ts[1]]) < cos_limit:
            feature.update((a, b))
    pts = v[sorted(feature)] if feature else np.zeros((0, 3))
    return pts, total / max(count, 1)


def inspect(sheen, mesh, light, threshold, grazing, tmp, name, with_suggest=True):
    out = os.path.join(tmp, name + "-spots.json")
    suggest = os.path.join(tmp, name + "-region.json")
    cmd = [sheen, "inspect", mesh, "--light", light, "--out", out]
    if with_suggest:
        cmd += ["--suggest", suggest]
    if threshold is not None:
        cmd += ["--threshold", str(threshold)]
    if grazing is not None:
        cmd += ["--grazing", str(grazing)]
    cmd += EXTRA
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return None, None, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "failed"
    spots = json.load(open(out))
    region = json.load(open(suggest))["vertices"] if os.path.exists(suggest) else []
    return spots, region, None


EXTRA = []


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sheen")
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--threshold", type=float)
    ap.add_argument("--grazing", type=float)
    ap.add_argument("--sharp", type=float, default=45.0, help="dihedral angle of a sharp edge, degrees")
    ap.add_argument("--json")
    ap.add_argument("--inspect-arg", action="append", default=[], help="passed on to sheen inspect")
    args = ap.parse_args()
    EXTRA.extend(args.inspect_arg)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in sorted(args.cases):
            meta = json.load(open(os.path.join(case, "meta.json")))
            name = meta["case"]
            light = os.path.join(case, "light.json")
            v, f = load_obj(os.path.join(case, "clean.obj"))
            features, mean_edge = feature_points(v, f, args.sharp)
            row = {"case": name, "split": meta["split"], "rms": meta.get("measured_rms_spacings", 0.0)}
            spots, _, err = inspect(args.sheen, os.path.join(case, "clean.obj"), light, args.threshold,
                                    args.grazing, tmp, name + "-clean", with_suggest=False)
            if err:
                row["error"] = err
                rows.append(row)
                print(f"{name}: {err}", file=sys.stderr)
                continue
            far = 0
            row["clean_list"] = []
            for s in spots["spots"]:
                c = np.array(s["center"])
                d = np.min(np.linalg.norm(features - c, axis=1)) if len(features) else math.inf
                if d > 8 * mean_edge:
                    far += 1
                row["clean_list"].append([s["score"], bool(d > 8 * mean_edge)])
            row["clean_spots"] = len(spots["spots"])
            row["false_spots"] = far
            row["clean_max"] = spots["max_score"]
            spots, suggested, err = inspect(args.sheen, os.path.join(case, "dented.obj"), light, args.threshold,
                                            args.grazing, tmp, name + "-dented")
            if err:
                row["error"] = err
                rows.append(row)
                continue
            site = v[meta["site"]]
            radius = meta["region_radius_edges"] * meta["mean_edge"]
            region = set(json.load(open(os.path.join(case, "region.json")))["vertices"])
            worst = spots["spots"][0] if spots["spots"] else None
            row["dented_spots"] = len(spots["spots"])
            row["dented_max"] = spots["max_score"]
            row["hit"] = bool(worst is not None and np.linalg.norm(np.array(worst["center"]) - site) <= 1.5 * radius)
            row["worst_score"] = worst["score"] if worst is not None else 0.0
            row["coverage"] = len(region & set(suggested)) / max(len(region), 1)
            rows.append(row)
            print(f"{name:24s} {row['split']:5s} clean {row['clean_spots']:3d} spots ({far} far from features, "
                  f"max {row['clean_max']:.3f}); dented max {row['dented_max']:.3f}, worst on the defect: "
                  f"{row['hit']}, suggest covers {row['coverage']:.2f}", flush=True)
    for split in ("tune", "check", "fresh"):
        half = [r for r in rows if r["split"] == split and "error" not in r]
        if not half:
            continue
        judged = [r for r in half if r["rms"] >= 0.05]
        false = sum(r["false_spots"] for r in half) / len(half)
        spots = sum(r["clean_spots"] for r in half) / len(half)
        hits = sum(1 for r in judged if r["hit"]) / max(len(judged), 1)
        coverage = sum(r["coverage"] for r in half) / len(half)
        errors = sum(1 for r in rows if r["split"] == split and "error" in r)
        print(f"{split}: {len(half)} cases ({errors} errors): false spots per clean mesh {false:.2f} "
              f"(all spots {spots:.2f}); worst spot on the defect {hits:.2f} of {len(judged)}; "
              f"suggest covers {coverage:.2f}")
    # The threshold by data: false spots and hits at other thresholds, from the spots found at this one.
    for split in ("tune", "check", "fresh"):
        half = [r for r in rows if r["split"] == split and "error" not in r]
        judged = [r for r in half if r["rms"] >= 0.05]
        if not half:
            continue
        cells = []
        for t in (0.1, 0.15, 0.2, 0.3, 0.5, 0.8):
            false = sum(sum(1 for sc, far in r["clean_list"] if far and sc >= t) for r in half) / len(half)
            hits = sum(1 for r in judged if r["hit"] and r["worst_score"] >= t) / max(len(judged), 1)
            cells.append(f"T={t}: false {false:.2f}, hits {hits:.2f}")
        print(f"{split} by threshold: " + "; ".join(cells))
    if args.json:
        json.dump(rows, open(args.json, "w"), indent=1)


if __name__ == "__main__":
    main()
