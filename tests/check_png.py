#!/usr/bin/env python3
"""Validate a PNG written by crumple's plot::png encoder using only the stdlib.

Usage: check_png.py FILE.png [WIDTH HEIGHT [RAW]]

Checks the signature, every chunk CRC, the IHDR fields (8-bit RGB or RGBA,
no interlace, and the expected size if given), that IEND is last, that the
concatenated IDAT data is a valid zlib stream (zlib verifies the Adler-32)
whose decompressed length is height*(1 + channels*width), and that every row
starts with a filter byte 0..4. With RAW (a file of raw row-major pixels),
the rows are unfiltered and compared byte for byte. Prints "OK ..." and
exits 0 on success; prints the problem and exits 1 otherwise.
"""
import struct
import sys
import zlib


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def unfilter(data, width, height, bpp):
    stride = width * bpp
    out = bytearray()
    prev = bytearray(stride)
    pos = 0
    for _ in range(height):
        f = data[pos]
        row = bytearray(data[pos + 1:pos + 1 + stride])
        pos += 1 + stride
        for i in range(stride):
            a = row[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 0:
                pred = 0
            elif f == 1:
                pred = a
            elif f == 2:
                pred = b
            elif f == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if (pa <= pb and pa <= pc) else (b if pb <= pc else c)
            row[i] = (row[i] + pred) & 0xFF
        out += row
        prev = row
    return bytes(out)


def main():
    if len(sys.argv) not in (2, 4, 5):
        fail(__doc__)
    blob = open(sys.argv[1], "rb").read()
    if blob[:8] != b"\x89PNG\r\n\x1a\n":
        fail("bad signature")
    pos, chunks = 8, []
    while pos < len(blob):
        if pos + 12 > len(blob):
            fail("truncated chunk header at %d" % pos)
        (length,) = struct.unpack(">I", blob[pos:pos + 4])
        kind = blob[pos + 4:pos + 8]
        data = blob[pos + 8:pos + 8 + length]
        if len(data) != length or pos + 12 + length > len(blob):
            fail("truncated %r chunk" % kind)
        (crc,) = struct.unpack(">I", blob[pos + 8 + length:pos + 12 + length])
        if zlib.crc32(kind + data) & 0xFFFFFFFF != crc:
            fail("CRC mismatch in %r chunk" % kind)
        chunks.append((kind, data))
        pos += 12 + length
    if not chunks or chunks[0][0] != b"IHDR" or len(chunks[0][1]) != 13:
        fail("first chunk is not a 13-byte IHDR")
    if chunks[-1] != (b"IEND", b""):
        fail("last chunk is not an empty IEND")
    w, h, depth, ctype, comp, filt, inter = struct.unpack(">IIBBBBB", chunks[0][1])
    if depth != 8 or ctype not in (2, 6) or comp or filt or inter:
        fail("unexpected IHDR fields %r" % ((depth, ctype, comp, filt, inter),))
    if w == 0 or h == 0:
        fail("zero dimension")
    if len(sys.argv) >= 4 and (w, h) != (int(sys.argv[2]), int(sys.argv[3])):
        fail("size %dx%d, expected %sx%s" % (w, h, sys.argv[2], sys.argv[3]))
    bpp = 3 if ctype == 2 else 4
    idat = b"".join(d for k, d in chunks if k == b"IDAT")
    try:
        raw = zlib.decompress(idat)
    except zlib.error as e:
        fail("zlib: %s" % e)
    if len(raw) != h * (1 + bpp * w):
        fail("decompressed %d bytes, expected %d" % (len(raw), h * (1 + bpp * w)))
    stride = 1 + bpp * w
    bad = [y for y in range(h) if raw[y * stride] > 4]
    if bad:
        fail("invalid filter byte in rows %r" % bad[:5])
    if len(sys.argv) == 5:
        want = open(sys.argv[4], "rb").read()
        got = unfilter(raw, w, h, bpp)
        if got != want:
            n = next((i for i in range(min(len(got), len(want))) if got[i] != want[i]), None)
            fail("pixels differ from raw file (first difference at byte %r)" % n)
    print("OK %dx%d %s %d bytes idat=%d" % (w, h, "RGB" if bpp == 3 else "RGBA", len(blob), len(idat)))


if __name__ == "__main__":
    main()
