#!/usr/bin/env python3
"""Integrity of `sheen fair` on every real-mesh case (issue 13): in both modes (the defaults and
`--free-border`), no face reversed against the input (the report's `reversed_faces`) and no vertex outside
the region changed, byte for byte in the OBJ's `v` lines.

    python3 scripts/fairing_integrity.py SHEEN_BINARY CASE_DIR...

CASE_DIR: directories written by scripts/make_real_cases.py (dented.obj, region.json with "vertices",
light.json). Prints one line per problem and a summary; exits 1 if any run failed or broke a rule.
"""
import json
import os
import subprocess
import sys
import tempfile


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
                if report["reversed_faces"] != 0 or moved != 0 or len(before) != len(after):
                    print(f"{label}: reversed faces {report['reversed_faces']}, outside vertices changed {moved}")
                    problems += 1
    print(f"{runs} runs, {problems} problems")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
