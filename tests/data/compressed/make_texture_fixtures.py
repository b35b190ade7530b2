"""Writes the texture fixtures of this folder: an 8x8 RGBA pattern as PNG and as lossless
WebP (Pillow, i.e. libwebp, so the WebP comes from an encoder independent of Lucent's
decoder), a 16x16 image of 4x4-texel blocks as PNG and, when the Basis Universal
reference encoder is given, as KTX2 (ETC1S and UASTC, with mips), a textured quad, and
glTF files that show them through a PNG, through EXT_texture_webp (required, and used with a
PNG fallback) and through KHR_texture_basisu (required, and used with a PNG fallback).

Run: python3 make_texture_fixtures.py [PATH_TO_basisu]   (without it, the KTX2 files are
left as they are)"""

import json
import struct
import subprocess
import sys

from PIL import Image

SIZE = 8


def pattern():
    img = Image.new("RGBA", (SIZE, SIZE))
    for y in range(SIZE):
        for x in range(SIZE):
            # Every texel differs; alpha stays opaque so blending cannot hide a difference.
            img.putpixel((x, y), (x * 32 + 16, y * 32 + 16, ((x + y) % 2) * 255, 255))
    return img


def blocks():
    """Every 4x4 block one colour and alpha, all different: the block codecs can keep each
    nearly exactly, and a flipped or shifted image cannot match."""
    img = Image.new("RGBA", (16, 16))
    for y in range(16):
        for x in range(16):
            bx, by = x // 4, y // 4
            img.putpixel((x, y), (bx * 64 + 32, by * 64 + 32, 224 - (bx + by) * 24, 255 - bx * 40))
    return img


def encode_ktx2(basisu):
    for name, flags in [("blocks_etc1s.ktx2", []), ("blocks_uastc.ktx2", ["-uastc"])]:
        subprocess.run([basisu, "-ktx2", *flags, "-mipmap", "blocks.png", "-output_file", name], check=True, stdout=subprocess.DEVNULL)


def quad_bin():
    positions = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    uvs = [(0, 1), (1, 1), (1, 0), (0, 0)]
    indices = [0, 1, 2, 0, 2, 3]
    data = b"".join(struct.pack("<3f", *p) for p in positions)
    data += b"".join(struct.pack("<2f", *t) for t in uvs)
    data += struct.pack("<6H", *indices)
    return data


def document(images, texture, used, required):
    doc = {
        "asset": {"version": "2.0", "generator": "make_texture_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0}, "extensions": {"KHR_materials_unlit": {}}}],
        "textures": [dict(texture, sampler=0)],
        "samplers": [{"magFilter": 9728, "minFilter": 9728}],
        "images": images,
        "buffers": [{"uri": "quad.bin", "byteLength": 92}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32, "target": 34962},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12, "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }
    doc["extensionsUsed"] = ["KHR_materials_unlit"] + used
    if required:
        doc["extensionsRequired"] = required
    return doc


def main():
    img = pattern()
    img.save("pattern.png")
    img.save("pattern.webp", lossless=True, exact=True)
    blocks().save("blocks.png")
    if len(sys.argv) > 1:
        encode_ktx2(sys.argv[1])
    open("quad.bin", "wb").write(quad_bin())
    png = {"uri": "pattern.png"}
    webp = {"uri": "pattern.webp"}
    blocks_png = {"uri": "blocks.png"}
    uastc = {"uri": "blocks_uastc.ktx2", "mimeType": "image/ktx2"}
    etc1s = {"uri": "blocks_etc1s.ktx2", "mimeType": "image/ktx2"}
    basisu = ["KHR_texture_basisu"]
    files = {
        "quad_png.gltf": document([png], {"source": 0}, [], []),
        "quad_webp.gltf": document([webp], {"extensions": {"EXT_texture_webp": {"source": 0}}}, ["EXT_texture_webp"], ["EXT_texture_webp"]),
        "quad_webp_fallback.gltf": document([png, webp], {"source": 0, "extensions": {"EXT_texture_webp": {"source": 1}}}, ["EXT_texture_webp"], []),
        "quad_blocks_png.gltf": document([blocks_png], {"source": 0}, [], []),
        "quad_basisu.gltf": document([uastc], {"extensions": {"KHR_texture_basisu": {"source": 0}}}, basisu, basisu),
        "quad_basisu_etc1s.gltf": document([etc1s], {"extensions": {"KHR_texture_basisu": {"source": 0}}}, basisu, basisu),
        "quad_basisu_fallback.gltf": document([blocks_png, uastc], {"source": 0, "extensions": {"KHR_texture_basisu": {"source": 1}}}, basisu, []),
    }
    for name, doc in files.items():
        with open(name, "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")


main()
