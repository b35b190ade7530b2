#!/usr/bin/env bash
# Runs every Lucent benchmark on a machine with a real GPU, from a release binary built
# elsewhere. Usage: scripts/bench-device.sh BIN CORPUS_DIR OUT_DIR [PART]
#   PART        1 (devices, gpu, render, scene), 2 (anim, thread scaling) or all (default):
#               each part fits a 10-minute command limit
#   BIN         the `lucent` release binary (built with `cargo build --release -p lucent`)
#   CORPUS_DIR  a folder with DamagedHelmet, 2CylinderEngine, SimpleInstancing, ToyCar, CesiumMan and
#               BrainStem (corpus layout)
#   OUT_DIR     where the JSON results go
# Where no Vulkan loader is installed, unpack loader .debs from ./.gl first (see docs/BENCHMARKS.md).
set -uo pipefail
bin=$1 corpus=$2 out=$3 part=${4:-all}
mkdir -p "$out"
if ! ldconfig -p | grep -q libvulkan.so.1 && [ -d .gl ]; then
  for f in .gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
[ -f "$icd" ] && export VK_DRIVER_FILES=$icd
"$bin" devices | tee "$out/devices.txt"
if [ "$part" != 2 ]; then
timeout 200 "$bin" bench gpu --instances 10000,100000,1000000 --json >"$out/gpu.json"
timeout 250 "$bin" bench render --corpus "$corpus" --json --frames 20 --spp 16 >"$out/render.json"
timeout 120 "$bin" bench scene --nodes 1000000 --iterations 15 --json >"$out/scene.json"
fi
if [ "$part" != 1 ]; then
man="$corpus/CesiumMan/glTF-Binary/CesiumMan.glb"
timeout 120 "$bin" bench anim --nodes 0 --model "$man" --model "$corpus/BrainStem/glTF-Binary/BrainStem.glb" \
  --crowd-model "$man" --crowd 1000 --frames 30 --json >"$out/anim-gpu.json"
# Parallel scaling of flattening and of posing (the machine has 16 cores).
for t in 1 2 4 8 16; do
  RAYON_NUM_THREADS=$t timeout 40 "$bin" bench scene --nodes 1000000 --iterations 7 --json >"$out/scene-t$t.json"
  RAYON_NUM_THREADS=$t timeout 40 "$bin" bench anim --frames 15 --json >"$out/anim-t$t.json"
done
timeout 60 "$bin" bench load --nodes 1000000 --json >"$out/load.json"
fi
cat "$out"/*.json
