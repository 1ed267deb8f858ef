"""Static checks of the Teensy 4.1 image: the boot structures the i.MX RT1062 boot ROM reads, the
vector table, the placement of every section, the absence of a heap, and that the .hex is the
ELF's flash image byte for byte. Exits 1 with one line per failed check.

  check_image.py <elf> <hex>
"""
import struct
import sys

import elf as elfmod
import ihex
import memory_map as mm

FCFB_TAG = 0x42464346       # "FCFB"
IVT_ADDRESS = mm.FLASH_BASE + 0x1000
IVT_HEADERS = (0x402000D1, 0x412000D1)  # tag 0xD1, length 0x0020 (big-endian), version 4.0/4.1
ALLOCATORS = ("malloc", "free", "calloc", "realloc", "_malloc_r", "_free_r", "_calloc_r",
              "_realloc_r", "_sbrk", "_sbrk_r", "memalign", "_Znwj", "_Znaj", "_ZdlPv", "_ZdaPv")
# FlexSPI LUT opcodes and the pad field (log2 of the pad count).
CMD_SDR, RADDR_SDR, DUMMY_SDR, READ_SDR = 0x01, 0x02, 0x0C, 0x09


def u32(image, address):
    missing = [a for a in range(address, address + 4) if a not in image]
    if missing:
        raise KeyError(f"0x{address:08x} is not in the flash image")
    return struct.unpack("<I", bytes(image[a] for a in range(address, address + 4)))[0]


def check_fcfb(flash, fail):
    base = mm.FLASH_BASE
    tag, version = u32(flash, base), u32(flash, base + 4)
    if tag != FCFB_TAG:
        fail(f"FlexSPI configuration block: tag 0x{tag:08x} at 0x{base:08x}, expected 0x{FCFB_TAG:08x}")
    if version >> 24 != ord("V") or (version >> 16) & 0xFF != 1:
        fail(f"FlexSPI configuration block: version 0x{version:08x}, expected 'V' 1.x.x")
    sample, device, pads, clock = (flash[base + 0x0C], flash[base + 0x44], flash[base + 0x45],
                                   flash[base + 0x46])
    if sample not in (0, 1, 3):
        fail(f"FlexSPI configuration block: readSampleClkSrc {sample}")
    if device != 1 or pads != 4:
        fail(f"FlexSPI configuration block: deviceType {device} (1: serial NOR), sflashPadType {pads} (4)")
    if not 1 <= clock <= 9:
        fail(f"FlexSPI configuration block: serialClkFreq {clock}")
    if u32(flash, base + 0x50) != 8 * 1024 * 1024:
        fail(f"FlexSPI configuration block: sflashA1Size {u32(flash, base + 0x50)}, expected 8 MB")
    # LUT sequence 0: the quad read, decoded instruction by instruction.
    instrs = []
    for w in range(4):
        word = u32(flash, base + 0x80 + 4 * w)
        instrs += [word & 0xFFFF, word >> 16]
    decoded = [(i >> 10, 1 << ((i >> 8) & 3), i & 0xFF) for i in instrs]
    expected = [(CMD_SDR, 1, 0xEB), (RADDR_SDR, 4, 24), (DUMMY_SDR, 4, 6), (READ_SDR, 4, None)]
    for k, (op, npads, operand) in enumerate(expected):
        got = decoded[k]
        if got[0] != op or got[1] != npads or (operand is not None and got[2] != operand):
            fail(f"FlexSPI configuration block: LUT[0] instruction {k} is {got}, expected {(op, npads, operand)}")
    if decoded[4][0] != 0:
        fail("FlexSPI configuration block: LUT[0] does not stop after the read")


def check_ivt(image, flash, fail):
    header = u32(flash, IVT_ADDRESS)
    if header not in IVT_HEADERS:
        fail(f"IVT header 0x{header:08x} at 0x{IVT_ADDRESS:08x}, expected 0x412000D1 or 0x402000D1")
    entry, _, dcd, boot_data, self_, csf = (u32(flash, IVT_ADDRESS + 4 * i) for i in range(1, 7))
    reset = image.symbol("mpc3_t41_reset")
    if reset is None or entry != reset or not entry & 1:
        fail(f"IVT entry 0x{entry:08x}, expected the reset handler mpc3_t41_reset "
             f"{'(missing)' if reset is None else f'0x{reset:08x}'} with the Thumb bit")
    elif mm.region_of(mm.regions(image), entry & ~1, 2) != "FLASH":
        fail(f"IVT entry 0x{entry:08x} is not in flash (nothing is copied yet when the ROM jumps)")
    if self_ != IVT_ADDRESS:
        fail(f"IVT self 0x{self_:08x}, expected 0x{IVT_ADDRESS:08x}")
    if dcd != 0 or csf != 0:
        fail(f"IVT DCD 0x{dcd:08x}, CSF 0x{csf:08x}: both must be 0 (none)")
    try:
        start, length, plugin = (u32(flash, boot_data + 4 * i) for i in range(3))
    except KeyError:
        fail(f"IVT boot_data 0x{boot_data:08x} points outside the flash image")
        return
    image_size = max(flash) + 1 - mm.FLASH_BASE
    if start != mm.FLASH_BASE:
        fail(f"boot data: start 0x{start:08x}, expected 0x{mm.FLASH_BASE:08x}")
    if length < image_size:
        fail(f"boot data: length {length} < the image's {image_size} bytes in flash")
    if plugin != 0:
        fail(f"boot data: plugin {plugin}, expected 0")


def check_vectors(image, regions, fail):
    table = image.symbol("mpc3_t41_vectors")
    if table is None:
        fail("no vector table (mpc3_t41_vectors)")
        return
    if table % 1024:
        fail(f"vector table at 0x{table:08x} is not 1024-byte aligned (VTOR)")
    sp, reset = struct.unpack("<II", image.read(table, 8))
    origin, size = regions["DTCM"]
    if sp != origin + size or sp != image.symbol("__stack_top__") or sp % 8:
        fail(f"vector table: initial SP 0x{sp:08x}, expected the DTCM top 0x{origin + size:08x} (__stack_top__)")
    if reset != image.symbol("mpc3_t41_reset"):
        fail(f"vector table: reset vector 0x{reset:08x} is not mpc3_t41_reset")


def check_sections(image, regions, fail):
    for s in image.sections:
        if not s.alloc or s.size == 0:
            continue
        home = mm.region_of(regions, s.addr, s.size)
        if home is None:
            fail(f"section {s.name} [0x{s.addr:08x}, +{s.size}) lies in no region (or across one's end)")
            continue
        if s.has_bytes and home != "FLASH":
            if s.lma == s.addr:
                fail(f"section {s.name} in {home} has no load address in flash (nothing copies it)")
            elif mm.region_of(regions, s.lma, s.size) != "FLASH":
                fail(f"section {s.name}: load address 0x{s.lma:08x} is not in flash")
    for name in ALLOCATORS:
        if image.symbol(name) is not None:
            fail(f"heap: the image links {name} (nothing may allocate)")


def check_hex(flash, hexed, fail):
    if not hexed:
        fail("hex: no data")
        return
    if min(hexed) != mm.FLASH_BASE:
        fail(f"hex starts at 0x{min(hexed):08x}, expected 0x{mm.FLASH_BASE:08x}")
    only_hex = sorted(set(hexed) - set(flash))
    only_elf = sorted(set(flash) - set(hexed))
    differ = [a for a in flash if a in hexed and hexed[a] != flash[a]]
    if only_hex or only_elf or differ:
        first = (only_hex + only_elf + differ)[0]
        fail(f"hex and ELF differ: {len(only_hex)} bytes only in the hex, {len(only_elf)} only in "
             f"the ELF, {len(differ)} different (first at 0x{first:08x})")


def main(argv):
    if len(argv) != 2:
        print(__doc__)
        return 2
    failures = []
    fail = failures.append
    image = elfmod.Elf(argv[0])
    try:
        hexed = ihex.read(argv[1])
    except ihex.HexError as e:
        fail(f"hex: {e}")
        hexed = {}
    flash = image.flash_image()
    try:
        regions = mm.regions(image)
    except mm.MapError as e:
        fail(str(e))
        regions = None
    check_hex(flash, hexed, fail)
    # The boot structures are read from the .hex: the bytes that reach the board.
    boot = hexed if hexed else flash
    for check in (lambda: check_fcfb(boot, fail), lambda: check_ivt(image, boot, fail)):
        try:
            check()
        except (KeyError, mm.MapError) as e:
            fail(f"boot structures: {e}")
    if regions:
        check_vectors(image, regions, fail)
        check_sections(image, regions, fail)
    for f in failures:
        print(f"check_image: FAILED: {f}")
    if not failures:
        print(f"check_image: {argv[0]} and {argv[1]}: boot header, vector table, "
              f"{sum(1 for s in image.sections if s.alloc and s.size)} sections, "
              f"no heap, {len(hexed)} hex bytes: all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
