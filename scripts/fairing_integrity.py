#!/usr/bin/env python3
"""Integrity of `sheen fair` on every real-mesh case (issue 13): in both modes (the defaults and
`--free-border`), no vertex outside the region changed (byte for byte in the OBJ's `v` lines) and no face
folded that the input had not (a face of the result facing against the clean mesh's where the input's
did not). Also printed, per run with any: the report's `reversed_faces` and the faces the result turns
against the input's orientation, counted here (they include folds of the input that the run undid).

    python3 scripts/fairing_integrity.py SHEEN_BINARY CASE_DIR...

CASE_DIR: directories written by scripts/make_real_cases.py (dented.obj, region.json with "vertices",
light.json). Prints one line per problem and a summary; exits 1 if any run failed or broke a rule.
"""
import json
import os
import subprocess
import sys
import tempfile


def faces_and_normals(path):
    """The triangles of an OBJ (fans for polygons) and each one's unnormalized normal."""
    v, f = [], []
    for line in open(path):
        if line.startswith("v "):
            v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            ids = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
            f.extend([ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1))
    def normal(t):
        a, b, c = (v[i] for i in t)
        u = [b[k] - a[k] for k in range(3)]
        w = [c[k] - a[k] for k in range(3)]
        return (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    return f, [normal(t) for t in f]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    binary, cases = sys.argv[1], sys.argv[2:]
    problems = runs = 0
    with tempfile.TemporaryDirectory() as tmp:
        out, rep = os.path.join(tmp, "out.obj"), os.path.join(tmp, "report.json")
        for case in cases:
            name = os.path.basename(os.path.normpath(case))
            region = set(json.load(open(os.path.join(case, "region.json")))["vertices"])
            before = [l for l in open(os.path.join(case, "dented.obj")) if l.startswith("v ")]
            _, n_input = faces_and_normals(os.path.join(case, "dented.obj"))
            _, n_truth = faces_and_normals(os.path.join(case, "clean.obj"))
            for mode in ([], ["--free-border"]):
                for f in (out, rep):
                    if os.path.exists(f):
                        os.remove(f)
                args = [binary, "fair", os.path.join(case, "dented.obj"), "--region",
                        os.path.join(case, "region.json"), "--light", os.path.join(case, "light.json"),
                        "--out", out, "--report", rep] + mode
                r = subprocess.run(args, capture_output=True, text=True)
                label = f"{name} {' '.join(mode) or 'default'}"
                if r.returncode != 0:
                    last = (r.stderr.strip().splitlines() or ["?"])[-1]
                    print(f"{label}: exit {r.returncode}: {last}")
                    problems += 1
                    continue
                runs += 1
                report = json.load(open(rep))
                after = [l for l in open(out) if l.startswith("v ")]
                moved = sum(1 for i, (a, b) in enumerate(zip(before, after)) if a != b and i not in region)
                _, n_out = faces_and_normals(out)
                flipped = sum(1 for a, b in zip(n_input, n_out) if dot(a, b) <= 0 and dot(a, a) > 0)
                new_folds = sum(1 for a, b, t in zip(n_input, n_out, n_truth) if dot(b, t) < 0 <= dot(a, t))
                if report["reversed_faces"] or flipped or new_folds:
                    print(f"{label}: reported reversed {report['reversed_faces']}, turned against the input "
                          f"{flipped}, new folds against the clean mesh {new_folds}")
                if new_folds != 0 or moved != 0 or len(before) != len(after):
                    print(f"{label}: PROBLEM: new folds {new_folds}, outside vertices changed {moved}")
                    problems += 1
    print(f"{runs} runs, {problems} problems")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
