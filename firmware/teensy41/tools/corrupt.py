"""Deliberately broken copies of the Teensy 4.1 image, one per kind, for the tests that prove the
checker and the loader test can fail. Each kind breaks one thing; ELF and hex are changed alike
unless the kind is about their difference:

  ivt-tag      the IVT's tag byte (0xD1) flipped
  fcfb-tag     the FlexSPI configuration block's first byte flipped
  boot-length  the boot data's image length set to 16 bytes
  hex-byte     one byte of the code's load image flipped in the hex only
  relocated    the hex moved to 0x20000000 (DTCM) as if linked for RAM: outside the loader's range

  corrupt.py <elf> <hex> <out-dir> <kind>...   writes <out-dir>/<kind>.elf and <kind>.hex
"""
import os
import struct
import sys

import elf as elfmod
import ihex

FLASH = 0x60000000
IVT = FLASH + 0x1000


def patch(image, elf_data, elf_image, address, new_bytes):
    for i, b in enumerate(new_bytes):
        image[address + i] = b
        off = elf_image.file_offset(address + i)
        elf_data[off] = b


def make(kind, elf_path, hex_path, out):
    e = elfmod.Elf(elf_path)
    data = bytearray(e.data)
    image = ihex.read(hex_path)
    if kind == "ivt-tag":
        patch(image, data, e, IVT, [image[IVT] ^ 0xFF])
    elif kind == "fcfb-tag":
        patch(image, data, e, FLASH, [image[FLASH] ^ 0xFF])
    elif kind == "boot-length":
        boot_data = e.symbol("mpc3_t41_boot_data")
        patch(image, data, e, boot_data + 4, struct.pack("<I", 16))
    elif kind == "hex-byte":
        code = e.section(".text.itcm")
        address = code.lma + code.size // 2
        image[address] ^= 0xFF
    elif kind == "relocated":
        image = {a - FLASH + 0x20000000: b for a, b in image.items()}
    else:
        raise SystemExit(f"corrupt.py: unknown kind {kind}")
    with open(os.path.join(out, kind + ".elf"), "wb") as f:
        f.write(data)
    ihex.write(os.path.join(out, kind + ".hex"), image)


def main(argv):
    if len(argv) < 4:
        print(__doc__)
        return 2
    elf_path, hex_path, out = argv[:3]
    os.makedirs(out, exist_ok=True)
    for kind in argv[3:]:
        make(kind, elf_path, hex_path, out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
