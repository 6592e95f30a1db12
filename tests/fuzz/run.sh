#!/usr/bin/env bash
# Runs glint's fuzz targets one after another on the stable toolchain, then minimises each corpus.
#   tests/fuzz/run.sh [seconds per target, default 600] [target ...]
# Needs cargo-fuzz (`cargo install cargo-fuzz`). Fork mode keeps going after a finding; crashing
# inputs land in tests/fuzz/artifacts/<target>/ and are replayed by `cargo test` (fuzz_replay.rs).
set -euo pipefail
cd "$(dirname "$0")/../.."
secs=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(toml_scene nff_scene obj_mtl tiny_render gltf_scene ply_mesh)
for t in "${targets[@]}"; do
  mkdir -p "tests/fuzz/artifacts/$t"
  echo "== $t: ${secs}s"
  cargo fuzz run --fuzz-dir tests/fuzz --sanitizer none -O "$t" -- \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
    -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -artifact_prefix="tests/fuzz/artifacts/$t/" 2>&1 | tee "tests/fuzz/target/$t.log" | grep -E "^#|INFO: fuzzed|CRASH|crash-|timeout-|oom-|DONE" | tail -20
  cargo fuzz cmin --fuzz-dir tests/fuzz --sanitizer none -O "$t" 2>&1 | tail -2
done
