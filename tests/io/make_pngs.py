#!/usr/bin/env python3
"""Hand-made PNG files for the reader's tests, written with zlib and struct only (no image library),
so that the C++ reader (libpng) is checked against an independent encoder.
Usage: make_pngs.py OUT_DIR"""
import struct
import sys
import zlib


def chunk(kind, data):
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def png(width, height, depth, colour, rows, extra=b""):
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    raw = b"".join(b"\x00" + r for r in rows)  # filter type 0 on every row
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    out = sys.argv[1]
    w, h = 5, 3
    # RGB8: pixel (x, y) = (10 x + y, 50 + 7 y, 255 - 13 x - y)
    rgb = [bytes(v for x in range(w) for v in (10 * x + y, 50 + 7 * y, 255 - 13 * x - y))
           for y in range(h)]
    files = {
        "rgb8.png": png(w, h, 8, 2, rgb),
        "gray8.png": png(w, h, 8, 0, [bytes(range(y, y + w)) for y in range(h)]),
        "rgb16.png": png(w, h, 16, 2, [bytes(6 * w) for _ in range(h)]),
        "rgba8.png": png(w, h, 8, 6, [bytes(4 * w) for _ in range(h)]),
        "palette.png": png(w, h, 8, 3, [bytes(w) for _ in range(h)],
                           chunk(b"PLTE", bytes([0, 0, 0, 255, 255, 255]))),
    }
    good = files["rgb8.png"]
    files["truncated.png"] = good[: len(good) - 30]
    files["header-only.png"] = good[:20]
    files["not-a-png.png"] = b"GIF89a" + bytes(40)
    bad = bytearray(good)
    bad[45] ^= 0xFF  # inside the IDAT data: the CRC no longer matches
    files["corrupt.png"] = bytes(bad)
    for name, data in files.items():
        with open(f"{out}/{name}", "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
