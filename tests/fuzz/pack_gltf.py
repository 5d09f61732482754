#!/usr/bin/env python3
"""Packs a .gltf and the side files it references into one fuzz_gltf input.

  pack_gltf.py IN.gltf OUT [--max-image-bytes N] [--max-total-bytes N]
  pack_gltf.py --unpack INPUT DIR      (writes DIR/fuzz.gltf and the side files)

The format is the one tests/fuzz/virtual_files.h reads (docs/fuzzing.md):
chunks of (uint32 little-endian length, payload); chunk 0 is the JSON text,
every later chunk is "name\\0bytes". Side files are the buffer and image
URIs of the document that are not data: URIs, percent-decoded, relative to
the .gltf's directory and present on disk. The loader only sniffs image
headers, so images are cut to --max-image-bytes (default 256) to keep seeds
small; buffers are kept whole. A side file that would take the input past
--max-total-bytes (default 262144, the runner's -max_len) is left out; exits
3, writing nothing, when the JSON alone is too big.
"""
import argparse
import json
import os
import re
import struct
import sys
import urllib.parse

MAX_SIDE_FILES = 8  # kMaxSideFiles in virtual_files.h


def valid_name(name: str) -> bool:
    segs = name.split("/")
    if len(segs) > 4:
        return False
    for s in segs:
        b = s.encode("utf-8")
        if not b or len(b) > 128 or s in (".", "..") or any(c < 0x20 or c == 0x7F for c in b):
            return False
    return True


def referenced_uris(text: str):
    """(uri, is_image) for every buffer / image URI; a regex when the JSON is broken."""
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError):
        doc = None
    out = []
    if isinstance(doc, dict):
        for key, is_image in (("buffers", False), ("images", True)):
            items = doc.get(key)
            if isinstance(items, list):
                for item in items:
                    if isinstance(item, dict) and isinstance(item.get("uri"), str):
                        out.append((item["uri"], is_image))
    else:
        for m in re.finditer(r'"uri"\s*:\s*"([^"\\]*)"', text):
            uri = m.group(1)
            out.append((uri, bool(re.search(r"\.(png|jpe?g|webp|ktx2|avif|dds)$", uri, re.I))))
    return out


def pack(gltf_path: str, max_image: int, max_total: int) -> bytes:
    with open(gltf_path, "rb") as f:
        raw = f.read()
    text = raw.decode("utf-8", errors="replace")
    base = os.path.dirname(os.path.abspath(gltf_path))
    chunks = [raw]
    seen = set()
    for uri, is_image in referenced_uris(text):
        if uri.startswith("data:") or len(chunks) > MAX_SIDE_FILES:
            continue
        name = urllib.parse.unquote(uri)
        if name in seen or not valid_name(name):
            continue
        path = os.path.normpath(os.path.join(base, name))
        if not path.startswith(base + os.sep) or not os.path.isfile(path):
            continue
        with open(path, "rb") as f:
            data = f.read(max_image) if is_image else f.read()
        chunk = name.encode("utf-8") + b"\0" + data
        if sum(4 + len(c) for c in chunks) + 4 + len(chunk) > max_total:
            continue  # too big for -max_len: the document goes without it
        seen.add(name)
        chunks.append(chunk)
    out = b"".join(struct.pack("<I", len(c)) + c for c in chunks)
    if len(out) > max_total:
        return b""
    return out


def unpack(input_path: str, out_dir: str) -> None:
    with open(input_path, "rb") as f:
        data = f.read()
    at, first = 0, True
    os.makedirs(out_dir, exist_ok=True)
    while len(data) - at >= 4:
        (n,) = struct.unpack_from("<I", data, at)
        at += 4
        payload = data[at : at + n]
        at += len(payload)
        if first:
            name, body, first = "fuzz.gltf", payload, False
        else:
            if b"\0" not in payload:
                continue
            raw_name, body = payload.split(b"\0", 1)
            name = raw_name.decode("utf-8", errors="replace")
            if not valid_name(name):
                continue
        path = os.path.join(out_dir, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(body)
        print(path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--unpack", action="store_true", help="INPUT DIR: write the JSON and side files of an input")
    ap.add_argument("--max-image-bytes", type=int, default=256)
    ap.add_argument("--max-total-bytes", type=int, default=262144)
    ap.add_argument("src")
    ap.add_argument("dst")
    a = ap.parse_args()
    if a.unpack:
        unpack(a.src, a.dst)
        return 0
    out = pack(a.src, a.max_image_bytes, a.max_total_bytes)
    if not out:
        return 3
    with open(a.dst, "wb") as f:
        f.write(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
