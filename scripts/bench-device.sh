#!/usr/bin/env bash
# Runs every Lucent benchmark on a machine with a real GPU, from a release binary built
# elsewhere. Usage: scripts/bench-device.sh BIN CORPUS_DIR OUT_DIR
#   BIN         the `lucent` release binary (built with `cargo build --release -p lucent`)
#   CORPUS_DIR  a folder with DamagedHelmet, 2CylinderEngine and SimpleInstancing (corpus layout)
#   OUT_DIR     where the JSON results go
# Where no Vulkan loader is installed, unpack loader .debs from ./.gl first (see docs/BENCHMARKS.md).
set -uo pipefail
bin=$1 corpus=$2 out=$3
mkdir -p "$out"
if ! ldconfig -p | grep -q libvulkan.so.1 && [ -d .gl ]; then
  for f in .gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
[ -f "$icd" ] && export VK_DRIVER_FILES=$icd
"$bin" devices | tee "$out/devices.txt"
timeout 200 "$bin" bench gpu --instances 10000,100000,1000000 --json >"$out/gpu.json"
timeout 250 "$bin" bench render --corpus "$corpus" --json --frames 20 --spp 16 >"$out/render.json"
timeout 120 "$bin" bench scene --nodes 1000000 --iterations 15 --json >"$out/scene.json"
cat "$out"/*.json
