#!/usr/bin/env bash
# Fills fuzz/corpus/load_gltf/ and fuzz/corpus/load_glb/ with seeds for the fuzz targets, from
# ../shared/corpus and ../shared/validator-tests (or LUCENT_SHARED/{corpus,validator-tests}).
#
# The targets see bytes only, never the files beside a model, so every seed is made
# self-contained where it can be:
# - each .gltf is copied as it is, and again with its external buffers (and images up to
#   16 KiB) inlined as base64 data URIs; that inlined document is also packed as a .glb
#   (buffer 0 in the BIN chunk);
# - each .glb is copied as it is, and its JSON chunk is written as a .gltf with the BIN chunk
#   as a data URI.
# Seeds larger than LUCENT_FUZZ_SEED_MAX bytes (default 65536) are left out: big inputs make
# every execution slow and give the mutator nothing the small ones don't. Files are named by
# their SHA-1, so running the script twice adds nothing twice. Usage: scripts/fuzz-seed.sh
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
shared=${LUCENT_SHARED:-$root/../shared}
max=${LUCENT_FUZZ_SEED_MAX:-65536}
for d in "$shared/corpus" "$shared/validator-tests"; do
    if [ ! -d "$d" ]; then
        echo "fuzz-seed: $d is missing" >&2
        exit 1
    fi
done

python3 - "$root/fuzz/corpus" "$max" "$shared/corpus" "$shared/validator-tests" <<'PY'
import base64, hashlib, json, os, struct, sys
from urllib.parse import unquote

out_root, limit, sources = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
IMAGE_INLINE_LIMIT = 16 * 1024
written = {"load_gltf": 0, "load_glb": 0}
skipped_large = 0

def emit(target, data):
    global skipped_large
    if len(data) > limit:
        skipped_large += 1
        return
    d = os.path.join(out_root, target)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, hashlib.sha1(data).hexdigest())
    if not os.path.exists(path):
        with open(path, "wb") as f:
            f.write(data)
        written[target] += 1

def data_uri(mime, data):
    return "data:%s;base64,%s" % (mime, base64.b64encode(data).decode("ascii"))

def read_relative(base, uri, size_limit=None):
    if uri.startswith("data:") or "://" in uri:
        return None
    path = os.path.join(base, unquote(uri))
    if not os.path.isfile(path):
        return None
    if size_limit is not None and os.path.getsize(path) > size_limit:
        return None
    with open(path, "rb") as f:
        return f.read()

def pad(data, byte):
    return data + byte * ((4 - len(data) % 4) % 4)

def pack_glb(doc, bin_data):
    js = pad(json.dumps(doc, separators=(",", ":")).encode("utf-8"), b" ")
    chunks = struct.pack("<II", len(js), 0x4E4F534A) + js
    if bin_data is not None:
        b = pad(bin_data, b"\0")
        chunks += struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks

def split_glb(data):
    if len(data) < 12 or data[:4] != b"glTF":
        return None, None
    at, js, bn = 12, None, None
    while at + 8 <= len(data):
        length, kind = struct.unpack_from("<II", data, at)
        body = data[at + 8:at + 8 + length]
        if kind == 0x4E4F534A and js is None:
            js = body
        elif kind == 0x004E4942 and bn is None:
            bn = body
        at += 8 + length
        at += (4 - at % 4) % 4
    return js, bn

def seed_gltf(path, data):
    emit("load_gltf", data)
    try:
        doc = json.loads(data)
    except ValueError:
        return
    if not isinstance(doc, dict):
        return
    base = os.path.dirname(path)
    changed = False
    for buf in doc.get("buffers", []) if isinstance(doc.get("buffers"), list) else []:
        if isinstance(buf, dict) and isinstance(buf.get("uri"), str):
            b = read_relative(base, buf["uri"])
            if b is not None:
                buf["uri"] = data_uri("application/octet-stream", b)
                changed = True
    for img in doc.get("images", []) if isinstance(doc.get("images"), list) else []:
        if isinstance(img, dict) and isinstance(img.get("uri"), str):
            b = read_relative(base, img["uri"], IMAGE_INLINE_LIMIT)
            if b is not None:
                mime = "image/png" if b.startswith(b"\x89PNG") else "image/jpeg"
                img["uri"] = data_uri(mime, b)
                changed = True
    if changed:
        emit("load_gltf", json.dumps(doc, separators=(",", ":")).encode("utf-8"))
    # The same document as a .glb, buffer 0 moved into the BIN chunk.
    buffers = doc.get("buffers")
    bin_data = None
    if isinstance(buffers, list) and buffers and isinstance(buffers[0], dict):
        uri = buffers[0].get("uri")
        if isinstance(uri, str) and uri.startswith("data:") and ";base64," in uri:
            try:
                bin_data = base64.b64decode(uri.split(",", 1)[1])
            except ValueError:
                bin_data = None
            if bin_data is not None:
                del buffers[0]["uri"]
    emit("load_glb", pack_glb(doc, bin_data))

def seed_glb(data):
    emit("load_glb", data)
    js, bn = split_glb(data)
    if js is None:
        return
    try:
        doc = json.loads(js)
    except ValueError:
        return
    buffers = doc.get("buffers") if isinstance(doc, dict) else None
    if bn is not None and isinstance(buffers, list) and buffers and isinstance(buffers[0], dict) \
            and "uri" not in buffers[0]:
        buffers[0]["uri"] = data_uri("application/octet-stream", bn)
    emit("load_gltf", json.dumps(doc, separators=(",", ":")).encode("utf-8"))

for source in sources:
    for dirpath, _, names in sorted(os.walk(source)):
        for name in sorted(names):
            path = os.path.join(dirpath, name)
            lower = name.lower()
            if not (lower.endswith(".gltf") or lower.endswith(".glb")):
                continue
            with open(path, "rb") as f:
                data = f.read()
            if data.startswith(b"glTF"):
                seed_glb(data)
            else:
                seed_gltf(path, data)

for target, n in written.items():
    total = len(os.listdir(os.path.join(out_root, target)))
    print("fuzz-seed: %s: %d new, %d in all" % (target, n, total))
print("fuzz-seed: %d seeds over %d bytes left out" % (skipped_large, limit))
PY
