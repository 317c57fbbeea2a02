#!/usr/bin/env python3
"""Writes the replay camera's recorded frames for the system test's full run: one effector frame
(a grey table with a blue block right of and below the image centre, so a task for "blue" objects
makes the controller turn and tilt towards it) and one shelf frame (three boards). PNG through the
standard library only (zlib + struct): the test must not depend on an imaging package.
usage: make_frames.py OUT_DIR   (writes OUT_DIR/effector/000.png and OUT_DIR/shelf/000.png)"""
import os
import struct
import sys
import zlib

W, H = 640, 480


def png(path, pixel):
    rows = b"".join(b"\x00" + bytes(c for x in range(W) for c in pixel(x, y)) for y in range(H))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(rows, 6)))
        f.write(chunk(b"IEND", b""))


def effector(x, y):
    if 400 <= x < 470 and 300 <= y < 360:
        return (30, 60, 210)  # the blue block
    return (150, 140, 125) if y > 160 else (200, 200, 205)  # table, wall


def shelf(x, y):
    if 80 <= x < 560 and any(b <= y < b + 12 for b in (90, 230, 370)):
        return (120, 85, 50)  # boards
    return (220, 220, 215)


def main():
    out = sys.argv[1]
    for name, fn in (("effector", effector), ("shelf", shelf)):
        os.makedirs(os.path.join(out, name), exist_ok=True)
        png(os.path.join(out, name, "000.png"), fn)


if __name__ == "__main__":
    main()
