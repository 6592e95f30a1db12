#!/bin/sh
# The kd sweep of kd_row.toml rebuilt as a parameter sweep: one render per value of kd for the
# middle ball of model_v2_diffuse.toml (ambient + Lambert), each a --set override. Run from the
# repository root; writes kd_0.0.png ... kd_1.0.png here.
set -eu
for kd in 0.0 0.2 0.4 0.6 0.8 1.0; do
  cargo run --release -q -- render scenes/model_v2_diffuse.toml \
    --set "material.ball1.kd=[$kd, $kd, $kd]" --set "material.ball1.ka=[$kd, $kd, $kd]" \
    -o "kd_$kd.png" --quiet
done
