#!/usr/bin/env bash
# Takes a screenshot of the real Sheen window under Xvfb (software rendering through lavapipe).
#
#   scripts/screenshot.sh [OUT.png] [-- sheen arguments...]
#
# Needs: xvfb xauth mesa-vulkan-drivers libvulkan1 imagemagick (see .ci/run). Builds the release binary
# if it is missing. SHEEN_SCREENSHOT_DELAY (seconds, default 8) is how long the window gets to settle.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/screenshot.png}"
shift || true
[ "${1:-}" = "--" ] && shift
bin="${SHEEN_BIN:-target/release/sheen}"
[ -x "$bin" ] || cargo build --release
export XDG_RUNTIME_DIR="$(mktemp -d)"
chmod 700 "$XDG_RUNTIME_DIR"
delay="${SHEEN_SCREENSHOT_DELAY:-8}"
mkdir -p "$(dirname "$out")"
xvfb-run -a -s "-screen 0 1280x800x24" bash -c "
  \"$bin\" $* &
  app=\$!
  sleep $delay
  import -window root \"$out\"
  kill \$app 2>/dev/null || true
  wait \$app 2>/dev/null || true
"
echo "wrote $out"
