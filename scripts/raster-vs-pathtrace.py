#!/usr/bin/env python3
"""Mean FLIP of the rasterizer against the path tracer, per model, with and without what the
rasterizer approximates (shadow maps; transmission), for docs/IMAGE_QUALITY.md; and of a second
path-traced image (another seed) against the first: the reference's own noise floor.

Usage: scripts/raster-vs-pathtrace.py LUCENT_BIN CORPUS_DIR OUT_DIR [SPP]

Needs the `flip-evaluator` package (PyPI, NVIDIA's FLIP) and Pillow. For each model it renders
the path tracer's image (SPP samples, default 256) as the reference, then the rasterizer's with
shadows on and off (`--shadow-map-size 0`) and, where the model uses KHR_materials_transmission,
the rasterizer's image of a copy of the file without that extension (what the rasterizer
showed before it rendered transmission: the surfaces opaque). Same camera, size and sky.
"""

import json
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import flip_evaluator

SIZE = "256x160"
# (corpus folder, file inside it)
MODELS = [
    (None, None),  # the built-in demo scene (a sun)
    ("LightsPunctualLamp", "glTF/LightsPunctualLamp.gltf"),
    ("TransmissionRoughnessTest", "glTF-Binary/TransmissionRoughnessTest.glb"),
    ("GlassVaseFlowers", "glTF-Binary/GlassVaseFlowers.glb"),
    ("ToyCar", "glTF/ToyCar.gltf"),
    ("DamagedHelmet", "glTF-Binary/DamagedHelmet.glb"),
]
TRANSMISSION = "KHR_materials_transmission"


def render(lucent, src, out, *extra):
    cmd = [lucent, "render", *([str(src)] if src else []), "--size", SIZE, "-o", str(out), *extra]
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)


def glb_json(data):
    length = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20 : 20 + length]), 20 + length


def without_transmission(src, out_dir):
    """A copy of the model whose materials lack KHR_materials_transmission, or None."""
    if src.suffix == ".glb":
        data = src.read_bytes()
        doc, end = glb_json(data)
    else:
        doc = json.loads(src.read_text())
    found = False
    for m in doc.get("materials", []):
        found |= m.get("extensions", {}).pop(TRANSMISSION, None) is not None
    if not found:
        return None
    for key in ("extensionsUsed", "extensionsRequired"):
        if TRANSMISSION in doc.get(key, []):
            doc[key].remove(TRANSMISSION)
    if src.suffix == ".glb":
        text = json.dumps(doc).encode()
        text += b" " * (-len(text) % 4)
        rest = data[end:]
        head = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + len(rest))
        copy = out_dir / src.name
        copy.write_bytes(head + struct.pack("<II", len(text), 0x4E4F534A) + text + rest)
        return copy
    # .gltf: copy its folder so relative URIs still resolve.
    folder = out_dir / "src"
    shutil.copytree(src.parent, folder, dirs_exist_ok=True)
    copy = folder / src.name
    copy.write_text(json.dumps(doc))
    return copy


def mean_flip(reference, test):
    return float(flip_evaluator.evaluate(str(reference), str(test), "LDR")[1])


def main():
    lucent, corpus, out = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    spp = sys.argv[4] if len(sys.argv) > 4 else "256"
    out.mkdir(parents=True, exist_ok=True)
    print("| model | path tracer, seed 2 (noise floor) | raster, shadows | raster, no shadows "
          "| raster, transmission ignored |")
    print("|---|---|---|---|---|")
    for folder, rel in MODELS:
        name = folder or "demo"
        src = corpus / folder / rel if folder else None
        d = out / name
        d.mkdir(exist_ok=True)
        pt = d / "pathtrace.png"
        render(lucent, src, pt, "--renderer", "pathtrace", "--spp", spp)
        render(lucent, src, d / "pathtrace-seed2.png", "--renderer", "pathtrace", "--spp", spp,
               "--seed", "2")
        render(lucent, src, d / "raster.png")
        render(lucent, src, d / "raster-noshadow.png", "--shadow-map-size", "0")
        cells = [mean_flip(pt, d / name) for name in
                 ("pathtrace-seed2.png", "raster.png", "raster-noshadow.png")]
        stripped = without_transmission(src, d) if src else None
        if stripped:
            render(lucent, stripped, d / "raster-opaque.png")
            cells.append(mean_flip(pt, d / "raster-opaque.png"))
        row = " | ".join(f"{c:.4f}" for c in cells) + (" | —" if len(cells) == 3 else "")
        print(f"| {name} | {row} |", flush=True)


if __name__ == "__main__":
    main()
