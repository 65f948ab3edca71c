#!/usr/bin/env bash
# Runs every fuzz target for SECONDS (default 600), two at a time, from the checked-in seeds plus the
# corpus of earlier runs; logs go to fuzz/logs/, crashes to fuzz/artifacts/<target>/.
# libFuzzer needs nightly features; the stable toolchain is told to allow them with RUSTC_BOOTSTRAP=1.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-600}"
export RUSTC_BOOTSTRAP=1
cargo fuzz build -O
mkdir -p logs
targets=(load_obj load_gltf load_stl load_ply load_off light_region_json mesh_pipeline gltf_buffer_uri output_paths)
run() {
  local t=$1
  mkdir -p "corpus/$t"
  cargo fuzz run -O "$t" "corpus/$t" "seeds/$t" -- -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 > "logs/$t.log" 2>&1 || echo "$t: stopped with a finding (see logs/$t.log)"
}
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  run "${targets[i]}" &
  if ((i + 1 < ${#targets[@]})); then run "${targets[i + 1]}" & fi
  wait
done
for t in "${targets[@]}"; do
  printf '%s: %s executions\n' "$t" "$(grep -o 'stat::number_of_executed_units: *[0-9]*' "logs/$t.log" | grep -o '[0-9]*$' || echo '?')"
done
