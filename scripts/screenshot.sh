#!/usr/bin/env bash
# Screenshots of the real Sheen window under Xvfb (software rendering through lavapipe), driven like a
# user with xdotool: the demo as it opens, the irregularity finder's heat map, then a lasso around the dent
# with its blue targets, then the faired result.
#
#   scripts/screenshot.sh [OUT_DIR [MODEL]]  (default docs/)
#
# With MODEL (a real mesh, e.g. the motorbike of scripts/fetch_real_meshes.sh) it also opens the app on it
# and writes OUT_DIR/screenshot-real.png: the lines with the grazing cut-off and the Mesh panel's counts.
#
# Writes OUT_DIR/screenshot.png (opened), screenshot-irregularities.png, screenshot-region.png (lasso +
# targets), screenshot-faired.png.
# Needs: xvfb xauth mesa-vulkan-drivers libvulkan1 imagemagick xdotool. Builds the release binary if it is
# missing. The pointer positions assume the default 1280 × 800 window and the demo's default view.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs}"
bin="${SHEEN_BIN:-target/release/sheen}"
[ -x "$bin" ] || cargo build --release
export XDG_RUNTIME_DIR="$(mktemp -d)"
export SHEEN_RECOVERY_DIR="$(mktemp -d)"
chmod 700 "$XDG_RUNTIME_DIR"
mkdir -p "$out"
xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
  set -e
  "$0" &
  app=$!
  sleep 10
  import -window root "$1/screenshot.png"
  # Hover before each click: egui acts on a click where the pointer already is. The first click on empty
  # panel space only gives the window the focus.
  click() { xdotool mousemove "$1" "$2"; sleep 0.5; xdotool click 1; sleep 0.5; }
  click 1150 740
  # The irregularity finder: the heat map on the lines and the worst spots; then off again.
  click 1016 61
  xdotool mousemove 1200 740
  sleep 4
  import -window root "$1/screenshot-irregularities.png"
  click 1016 61
  sleep 2
  # The Lasso tool, then a freehand loop around the dent (an ellipse on screen: the panel is seen obliquely).
  click 1107 140
  sleep 1
  cx=700; cy=355
  xdotool mousemove $((cx + 95)) $cy
  sleep 0.3
  xdotool mousedown 1
  for i in $(seq 0 36); do
    x=$(awk -v c=$cx -v i=$i "BEGIN { printf \"%d\", c + 95 * cos(i / 36 * 6.2832) }")
    y=$(awk -v c=$cy -v i=$i "BEGIN { printf \"%d\", c + 40 * sin(i / 36 * 6.2832) }")
    xdotool mousemove $x $y
    sleep 0.05
  done
  xdotool mouseup 1
  xdotool mousemove 1200 700
  sleep 4
  import -window root "$1/screenshot-region.png"
  # The Fair button sits under the parameters once a region exists.
  click 1027 523
  sleep 6
  import -window root "$1/screenshot-faired.png"
  kill $app 2>/dev/null || true
  wait $app 2>/dev/null || true
' "$bin" "$out"
if [ -n "${2:-}" ]; then
  # A recovery folder of its own: the demo run above was killed with unsaved work, which the app would
  # offer back on this start.
  export SHEEN_RECOVERY_DIR="$(mktemp -d)"
  xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
    "$0" view "$2" &
    app=$!
    # A large model loads, counts its health and draws its lines in the background.
    sleep "${SHEEN_REAL_WAIT:-60}"
    import -window root "$1/screenshot-real.png"
    kill $app 2>/dev/null || true
    wait $app 2>/dev/null || true
  ' "$bin" "$out" "$2"
  echo "wrote $out/screenshot-real.png"
fi
echo "wrote $out/screenshot.png, $out/screenshot-irregularities.png, $out/screenshot-region.png, $out/screenshot-faired.png"
