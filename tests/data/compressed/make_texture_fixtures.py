"""Writes the texture fixtures of this folder: an 8x8 RGBA pattern as PNG and as lossless
WebP (Pillow, i.e. libwebp, so the WebP comes from an encoder independent of Lucent's
decoder), a textured quad, and glTF files that show the pattern through a PNG, through
EXT_texture_webp (required, and used with a PNG fallback) and through KHR_texture_basisu
(required, and used with a PNG fallback).  Run: python3 make_texture_fixtures.py"""

import base64
import json
import struct

from PIL import Image

SIZE = 8


def pattern():
    img = Image.new("RGBA", (SIZE, SIZE))
    for y in range(SIZE):
        for x in range(SIZE):
            # Every texel differs; alpha stays opaque so blending cannot hide a difference.
            img.putpixel((x, y), (x * 32 + 16, y * 32 + 16, ((x + y) % 2) * 255, 255))
    return img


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
    open("quad.bin", "wb").write(quad_bin())
    # Not a real KTX2 file: Lucent never decodes one, it only has to pass it over.
    ktx2 = "data:image/ktx2;base64," + base64.b64encode(b"\xabKTX 20\xbb\r\n\x1a\n").decode()
    png = {"uri": "pattern.png"}
    webp = {"uri": "pattern.webp"}
    basis = {"uri": ktx2}
    files = {
        "quad_png.gltf": document([png], {"source": 0}, [], []),
        "quad_webp.gltf": document([webp], {"extensions": {"EXT_texture_webp": {"source": 0}}}, ["EXT_texture_webp"], ["EXT_texture_webp"]),
        "quad_webp_fallback.gltf": document([png, webp], {"source": 0, "extensions": {"EXT_texture_webp": {"source": 1}}}, ["EXT_texture_webp"], []),
        "quad_basisu.gltf": document([basis], {"extensions": {"KHR_texture_basisu": {"source": 0}}}, ["KHR_texture_basisu"], ["KHR_texture_basisu"]),
        "quad_basisu_fallback.gltf": document([png, basis], {"source": 0, "extensions": {"KHR_texture_basisu": {"source": 1}}}, ["KHR_texture_basisu"], []),
    }
    for name, doc in files.items():
        with open(name, "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")


main()
