"""The Teensy 4.1's memory map as the image configures it: the fixed regions of the i.MX RT1062
and the ITCM/DTCM sizes decoded from the FlexRAM words the reset handler writes (the ELF symbol
mpc3_t41_flexram: IOMUXC_GPR_GPR17, then GPR14), so that the linker script is checked against
what the hardware will be told, not against itself."""
import struct

FLASH_BASE = 0x60000000
# The W25Q64JV holds 8 MB; teensy_loader_cli accepts addresses below 0x607C0000 only (the top
# 256 KB hold EEPROM emulation and the recovery image).
FLASH_SIZE = 0x7C0000
ITCM_BASE = 0x00000000
DTCM_BASE = 0x20000000
OCRAM_BASE = 0x20200000  # OCRAM2, independent of FlexRAM
OCRAM_SIZE = 512 * 1024
BANK = 32 * 1024
BANKS = 16


class MapError(ValueError):
    pass


def flexram_words(elf):
    address = elf.symbol("mpc3_t41_flexram")
    if address is None:
        raise MapError("no symbol mpc3_t41_flexram (the FlexRAM words of the reset handler)")
    return struct.unpack("<II", elf.read(address, 8))


def tcm_size_from_code(code):
    """GPR14 size code: 0 none, 3..10 = 4 KB .. 512 KB (2^(code-1) KB)."""
    if code == 0:
        return 0
    if not 3 <= code <= 10:
        raise MapError(f"GPR14: invalid TCM size code {code}")
    return 1024 << (code - 1)


def regions(elf):
    """{name: (origin, length)} for FLASH, ITCM, DTCM, OCRAM; checks GPR17 against GPR14."""
    gpr17, gpr14 = flexram_words(elf)
    kinds = [(gpr17 >> (2 * b)) & 3 for b in range(BANKS)]
    itcm, dtcm = kinds.count(3) * BANK, kinds.count(2) * BANK
    itcm_code, dtcm_code = (gpr14 >> 16) & 0xF, (gpr14 >> 20) & 0xF
    if tcm_size_from_code(itcm_code) != itcm:
        raise MapError(f"FlexRAM: GPR17 gives {itcm // 1024} KB ITCM, GPR14 says "
                       f"{tcm_size_from_code(itcm_code) // 1024} KB")
    if tcm_size_from_code(dtcm_code) != dtcm:
        raise MapError(f"FlexRAM: GPR17 gives {dtcm // 1024} KB DTCM, GPR14 says "
                       f"{tcm_size_from_code(dtcm_code) // 1024} KB")
    return {"FLASH": (FLASH_BASE, FLASH_SIZE), "ITCM": (ITCM_BASE, itcm),
            "DTCM": (DTCM_BASE, dtcm), "OCRAM": (OCRAM_BASE, OCRAM_SIZE)}


def region_of(regions_, start, size):
    """The name of the region holding [start, start + size), or None."""
    for name, (origin, length) in regions_.items():
        if origin <= start and start + size <= origin + length:
            return name
    return None
