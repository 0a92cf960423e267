#!/usr/bin/env python3
"""List the GPU code embedded in an executable's .nv_fatbin section (what `cuobjdump --list-elf
--list-ptx` prints), for machines without cuobjdump.

    python3 scripts/fatbin_list.py BINARY [--require-ptx 80] [--require-elf 80]

Prints one line per distinct (kind, arch) with the number of entries and their bytes, e.g.
    ELF  sm_80       412 entries   9.1 MB
    PTX  compute_80  412 entries   2.3 MB (compressed)
Exit status 1 if a --require-* kind/arch is missing or the binary has no fatbin.
Format (NVIDIA's fat binary container, little endian): containers of a 16-byte header
(u32 magic 0xBA55ED50, u16 version, u16 header size, u64 size of the entries that follow),
then entries, each a header (u16 kind 1 = PTX, 2 = ELF; u16; u32 header size; u64 payload
size; u32 compressed size; u32; u16 minor; u16 major; u32 arch; ...; u64 flags at offset 40)
followed by its payload.
"""
import struct
import sys
from collections import defaultdict

MAGIC = 0xBA55ED50


def section(data, want):
    if data[:4] != b"\x7fELF" or data[4] != 2:
        raise SystemExit("fatbin_list: not a 64-bit ELF file")
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    secs = []
    for i in range(shnum):
        name, typ, flags, addr, off, size = struct.unpack_from("<IIQQQQ", data, shoff + i * shentsize)
        secs.append((name, off, size))
    stroff = secs[shstrndx][1]
    for name, off, size in secs:
        end = data.index(b"\0", stroff + name)
        if data[stroff + name:end].decode() == want:
            return data[off:off + size]
    return None


def entries(fb):
    pos = 0
    while pos + 16 <= len(fb):
        magic, ver, hsz, size = struct.unpack_from("<IHHQ", fb, pos)
        if magic != MAGIC:
            pos += 8  # padding between containers
            continue
        p, end = pos + hsz, pos + hsz + size
        while p + 48 <= end:
            kind, _, ehsz, psize = struct.unpack_from("<HHIQ", fb, p)
            arch, = struct.unpack_from("<I", fb, p + 28)
            flags, = struct.unpack_from("<Q", fb, p + 40)
            if ehsz == 0:
                break
            yield kind, arch, psize, bool(flags & 0x2000)
            p += ehsz + psize
        pos = end


def main(argv):
    if not argv or argv[0].startswith("-"):
        print(__doc__)
        return 2
    path, req = argv[0], []
    i = 1
    while i < len(argv):
        if argv[i] in ("--require-ptx", "--require-elf") and i + 1 < len(argv):
            req.append((1 if argv[i] == "--require-ptx" else 2, int(argv[i + 1])))
            i += 2
        else:
            raise SystemExit("fatbin_list: unknown argument " + argv[i])
    data = open(path, "rb").read()
    fb = section(data, ".nv_fatbin")
    if fb is None:
        print(f"{path}: no .nv_fatbin section (no GPU code)")
        return 1
    tally = defaultdict(lambda: [0, 0, False])
    for kind, arch, size, comp in entries(fb):
        t = tally[(kind, arch)]
        t[0] += 1
        t[1] += size
        t[2] |= comp
    for (kind, arch), (n, b, comp) in sorted(tally.items()):
        name = {1: "PTX", 2: "ELF"}.get(kind, f"kind{kind}")
        target = ("compute_" if kind == 1 else "sm_") + str(arch)
        print(f"{name:4s} {target:11s} {n:5d} entries {b / 1e6:7.2f} MB{' (compressed)' if comp else ''}")
    missing = [r for r in req if r not in tally]
    for kind, arch in missing:
        print(f"missing: {'PTX compute' if kind == 1 else 'ELF sm'}_{arch}")
    return 1 if missing or not tally else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
