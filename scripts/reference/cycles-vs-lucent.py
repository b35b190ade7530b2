#!/usr/bin/env python3
"""Lucent's path tracer and rasterizer against an independent path tracer, Blender's Cycles,
per model: mean HDR-FLIP of each against a Cycles image, beside the FLIP between two Cycles
images of different seeds (the reference's own noise floor) and between two of Lucent's path
tracer (its noise at the same sample count). For docs/IMAGE_QUALITY.md.

Usage: scripts/reference/cycles-vs-lucent.py LUCENT_BIN CORPUS_DIR OUT_DIR [SAMPLES [MODEL,...]]

Needs Blender — the `blender` command (Debian 12 packages 3.4), or, with BLENDER_PYTHON set to a
Python that has the `bpy` module (PyPI `bpy`, Blender 4.2 with Principled BSDF v2), that one;
its glTF importer turns glTF materials into Principled BSDFs — and the `flip-evaluator` package
(PyPI). Same camera (Blender's script frames the model the way
`lucent render` does and writes the camera; Lucent is given it with --look-at / --fov), same
size, a uniform white environment, linear EXR images.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import flip_evaluator

SIZE = "256x160"
HERE = Path(__file__).resolve().parent
MODELS = [
    "Box/glTF/Box.gltf",
    "MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb",
    "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
    "ClearCoatTest/glTF-Binary/ClearCoatTest.glb",
    "SpecularTest/glTF-Binary/SpecularTest.glb",
    "TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb",
    "SheenChair/glTF/SheenChair.gltf",
    "ToyCar/glTF/ToyCar.gltf",
    "IridescenceSuzanne/glTF-Binary/IridescenceSuzanne.glb",
    "AnisotropyStrengthTest/glTF-Binary/AnisotropyStrengthTest.glb",
]


def cycles(model, out, samples, seed, camera):
    script = str(HERE / "cycles_render.py")
    python = os.environ.get("BLENDER_PYTHON")
    blender = [python, script] if python else ["blender", "-b", "--factory-startup", "-P", script]
    subprocess.run(
        [*blender, "--", str(model), str(out), str(samples), str(seed), SIZE, str(camera)],
        check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )


def lucent(binary, model, out, camera, *extra):
    cam = json.loads(camera.read_text())
    look = ",".join(f"{v:.6f}" for v in cam["eye"] + cam["target"])
    subprocess.run(
        [binary, "render", str(model), "--size", SIZE, "--env", "white", "--look-at", look,
         "--fov", str(cam["yfov_degrees"]), "-o", str(out), *extra],
        check=True, stderr=subprocess.DEVNULL,
    )


def flip(reference, test):
    return float(flip_evaluator.evaluate(str(reference), str(test), "HDR")[1])


def main():
    binary, corpus, out = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    samples = int(sys.argv[4]) if len(sys.argv) > 4 else 256
    only = sys.argv[5].split(",") if len(sys.argv) > 5 else None
    out.mkdir(parents=True, exist_ok=True)
    print("| model | Cycles seed 2 (Cycles' noise) | Lucent path tracer, seed 2 (Lucent's noise) "
          "| Lucent path tracer | Lucent rasterizer |")
    print("|---|---|---|---|---|")
    for rel in MODELS:
        name = rel.split("/")[0]
        if only and name not in only:
            continue
        model = corpus / rel
        d = out / name
        d.mkdir(exist_ok=True)
        camera = d / "camera.json"
        try:
            cycles(model, d / "cycles1.exr", samples, 1, camera)
        except subprocess.CalledProcessError:
            # Blender's importer refuses files that require an extension it lacks.
            print(f"| {name} | — | — | — | — (this Blender does not import it) |", flush=True)
            continue
        cycles(model, d / "cycles2.exr", samples, 2, d / "camera2.json")
        lucent(binary, model, d / "pathtrace.exr", camera,
               "--renderer", "pathtrace", "--spp", str(samples))
        lucent(binary, model, d / "pathtrace2.exr", camera,
               "--renderer", "pathtrace", "--spp", str(samples), "--seed", "2")
        lucent(binary, model, d / "raster.exr", camera)
        ref = d / "cycles1.exr"
        cells = [flip(ref, d / "cycles2.exr"), flip(d / "pathtrace.exr", d / "pathtrace2.exr")]
        cells += [flip(ref, d / n) for n in ("pathtrace.exr", "raster.exr")]
        print(f"| {name} | " + " | ".join(f"{c:.4f}" for c in cells) + " |",
              flush=True)


if __name__ == "__main__":
    main()
