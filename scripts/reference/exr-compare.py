"""Where two linear EXR images of the same view differ, beyond one FLIP number: brightness
ratio over the whole image and over 8x8 tiles, mean RGB of the pixels darker than the sky in
the second image, the share of the difference on edges, and what a one-pixel shift does there.
For docs/IMAGE_QUALITY.md.

Run with a Python that has the `bpy` module (it reads the EXR files):
  $BLENDER_PYTHON scripts/reference/exr-compare.py -- LUCENT.exr CYCLES.exr
"""

import sys

import bpy
import numpy as np

TILES = 8


def load(path):
    image = bpy.data.images.load(path)
    width, height = image.size
    pixels = np.array(image.pixels[:], dtype=np.float32).reshape(height, width, 4)
    return pixels[::-1, :, :3]


def tile_ratios(a, b):
    h, w = a.shape[0] // TILES, a.shape[1] // TILES
    return [
        a[r:r + h, c:c + w].mean() / max(b[r:r + h, c:c + w].mean(), 1e-6)
        for r in range(0, h * TILES, h)
        for c in range(0, w * TILES, w)
    ]


def edges(luminance):
    g = np.zeros_like(luminance)
    g[1:-1, 1:-1] = np.maximum(
        np.abs(luminance[2:, 1:-1] - luminance[:-2, 1:-1]),
        np.abs(luminance[1:-1, 2:] - luminance[1:-1, :-2]),
    )
    return g > 0.1


def main():
    a_path, b_path = sys.argv[sys.argv.index("--") + 1:]
    a, b = load(a_path), load(b_path)
    ratios = tile_ratios(a, b)
    print(f"brightness ratio {a.mean() / b.mean():.4f}; tiles {min(ratios):.3f}–{max(ratios):.3f}")
    not_sky = b.min(axis=2) < 0.9
    print("mean RGB off the sky:", a[not_sky].mean(axis=0), "vs", b[not_sky].mean(axis=0))
    diff = np.abs(a - b).mean(axis=2)
    edge = edges(b.mean(axis=2))
    print(f"edge pixels {100 * edge.mean():.1f} %, carrying {100 * diff[edge].sum() / diff.sum():.1f} % of the difference")
    for dx, dy in [(0, 0), (1, 0), (0, 1)]:
        shifted = np.roll(np.roll(a, dy, axis=0), dx, axis=1)
        print(f"shift ({dx}, {dy}): mean difference on edges {np.abs(shifted - b).mean(axis=2)[edge].mean():.4f}")


main()
