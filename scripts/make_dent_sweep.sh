#!/usr/bin/env bash
# The make_dent.py sweep of the quality benchmark (BENCHMARKS.md): the three defects at several
# resolutions, seeds, sizes, amplitudes and places, including defects near the mesh's border.
#
#   scripts/make_dent_sweep.sh OUT_DIR      then   sheen bench quality --no-builtin --case-dir OUT_DIR/* ...
#
# Needs python3 with numpy and scipy (shared/bench/make_dent.py).
set -euo pipefail
out="${1:?usage: scripts/make_dent_sweep.sh OUT_DIR}"
here="$(cd "$(dirname "$0")/.." && pwd)"
gen="${MAKE_DENT:-$here/../shared/bench/make_dent.py}"
mkdir -p "$out"
while read -r name args; do
  [ -z "$name" ] && continue
  # shellcheck disable=SC2086
  python3 "$gen" "$out/$name" $args > /dev/null
done <<'CASES'
gauss --mode gauss
ripple --mode ripple
scratch --mode scratch
g1 --mode gauss --seed 1
g2 --mode gauss --seed 2 --n 80 --rho 0.15
g3 --mode gauss --seed 3 --n 160 --rho 0.09 --center -0.2 0.3
g4 --mode gauss --seed 4 --amp 0.008 --center 0.4 0.2
g5 --mode gauss --n 240 --seed 3
g6 --mode gauss --n 60 --seed 6
r1 --mode ripple --seed 1
r2 --mode ripple --seed 5 --n 90 --rho 0.15
r3 --mode ripple --seed 6 --n 150 --center -0.3 -0.2
r4 --mode ripple --n 240 --seed 5
r5 --mode ripple --n 60 --seed 8 --rho 0.2
s1 --mode scratch --seed 1
s2 --mode scratch --seed 8 --scratch-angle 75
s3 --mode scratch --seed 9 --scratch-angle -20 --n 100
s4 --mode scratch --seed 10 --scratch-width 0.35 --n 140
s5 --mode scratch --seed 11 --scratch-angle 16.7
s6 --mode scratch --n 240 --seed 4
s7 --mode scratch --n 60 --seed 7
a1 --mode gauss --amp 0.02
a2 --mode ripple --amp 0.012
c1 --n 40 --mode gauss
c2 --n 40 --mode ripple --rho 0.2
c3 --n 40 --mode scratch --rho 0.2
c4 --n 30 --mode gauss --rho 0.25
e1 --mode gauss --center 0.75 0.7
e2 --mode scratch --center -0.7 0.6 --scratch-angle 60
CASES
echo "wrote $(ls "$out" | wc -l) cases under $out"
