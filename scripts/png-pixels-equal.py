#!/usr/bin/env python3
"""Do two PNG files, or every PNG of two folders (by relative path), decode
to the same pixels? `scripts/png-pixels-equal.py A B`; exit 1 if any differ
or is missing on one side. Used to show that the libspng encoder
(runner/pipeline/src/images.cpp) writes the pictures the earlier
uncompressed writer wrote: compare a run folder of each, e.g.
`scripts/png-pixels-equal.py OLD_RUN/artifacts NEW_RUN/artifacts`.
A decoder of its own (zlib and the five PNG filters of the standard), so the
check does not trust the encoder's library: 8-bit grey, RGB or RGBA, no
interlace, the only kinds the runner writes."""
import os
import struct
import sys
import zlib


def pixels(path):
    data = open(path, 'rb').read()
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        raise ValueError(f'{path}: not a PNG file')
    pos, idat, ihdr = 8, b'', None
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if zlib.crc32(kind + body) != struct.unpack('>I', data[pos + 8 + n:pos + 12 + n])[0]:
            raise ValueError(f'{path}: chunk {kind!r} fails its CRC')
        if kind == b'IHDR':
            ihdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    width, height, depth, color, _, _, interlace = ihdr
    channels = {0: 1, 2: 3, 6: 4}.get(color)
    if depth != 8 or channels is None or interlace:
        raise ValueError(f'{path}: only 8-bit grey, RGB or RGBA without interlace (depth {depth}, colour {color})')
    raw, bpp, stride = zlib.decompress(idat), channels, width * channels
    out, prev = bytearray(), bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        row = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = row[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                row[i] = (row[i] + a) & 255
            elif f == 2:
                row[i] = (row[i] + b) & 255
            elif f == 3:
                row[i] = (row[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            elif f != 0:
                raise ValueError(f'{path}: row {y}: unknown filter {f}')
        out += row
        prev = row
    return (width, height, channels), bytes(out)


def pngs(root):
    if os.path.isfile(root):
        return {'': root}
    found = {}
    for d, _, names in os.walk(root):
        for n in names:
            if n.endswith('.png'):
                found[os.path.relpath(os.path.join(d, n), root)] = os.path.join(d, n)
    return found


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = pngs(sys.argv[1]), pngs(sys.argv[2])
    bad = 0
    for rel in sorted(set(a) | set(b)):
        if rel not in a or rel not in b:
            print(f'{rel or sys.argv[1]}: only in {sys.argv[1] if rel in a else sys.argv[2]}')
            bad += 1
            continue
        pa, pb = pixels(a[rel]), pixels(b[rel])
        same_bytes = open(a[rel], 'rb').read() == open(b[rel], 'rb').read()
        if pa != pb:
            print(f'{rel}: pixels differ ({pa[0]} vs {pb[0]})')
            bad += 1
        else:
            print(f'{rel}: same pixels ({pa[0][0]}x{pa[0][1]}){"" if not same_bytes else ", same bytes"}')
    print(f'{len(set(a) | set(b)) - bad} of {len(set(a) | set(b))} PNG files decode to the same pixels')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
