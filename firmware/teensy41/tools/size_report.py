"""Size report of the Teensy 4.1 image, run after every link: flash, ITCM, DTCM and OCRAM use
against their region and budget, and the DTCM left for the stack against the stack reserve.
Exits 1 (failing the build) when a budget is exceeded.

  size_report.py <elf> --flash-max N --itcm-max N --dtcm-max N --ocram-max N --stack-min N
"""
import argparse
import sys

import elf as elfmod
import memory_map


def kb(n):
    return f"{n / 1024:8.1f} KB"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("elf")
    for name in ("flash", "itcm", "dtcm", "ocram"):
        p.add_argument(f"--{name}-max", type=int, required=True)
    p.add_argument("--stack-min", type=int, required=True)
    a = p.parse_args(argv)

    image = elfmod.Elf(a.elf)
    regions = memory_map.regions(image)
    used = {name: 0 for name in regions}
    for s in image.sections:
        if s.alloc and s.size > 0:
            name = memory_map.region_of(regions, s.addr, s.size)
            if name is None:
                print(f"size report: section {s.name} at 0x{s.addr:08x} is in no region")
                return 1
            if name != "FLASH":
                used[name] += s.size
    # Flash: the whole span from 0x60000000 to the last loaded byte (the gap before the IVT too).
    loaded = image.flash_image()
    used["FLASH"] = max(loaded) + 1 - memory_map.FLASH_BASE if loaded else 0
    dtcm_origin, dtcm_size = regions["DTCM"]
    dtcm_end = max((s.addr + s.size for s in image.sections
                    if s.alloc and s.size > 0 and dtcm_origin <= s.addr < dtcm_origin + dtcm_size),
                   default=dtcm_origin)
    stack_top = image.symbol("__stack_top__")
    headroom = stack_top - dtcm_end
    reserve = image.symbol("__stack_reserve__")

    budgets = {"FLASH": a.flash_max, "ITCM": a.itcm_max, "DTCM": a.dtcm_max, "OCRAM": a.ocram_max}
    labels = {"FLASH": "flash image", "ITCM": "ITCM code", "DTCM": "DTCM static", "OCRAM": "OCRAM"}
    failures = []
    print(f"Teensy 4.1 size report ({a.elf}):")
    print(f"  {'':14}{'used':>11}  {'region':>11}  {'budget':>11}")
    for name in ("FLASH", "ITCM", "DTCM", "OCRAM"):
        size = regions[name][1]
        print(f"  {labels[name]:14}{kb(used[name]):>11}  {kb(size):>11}  {kb(budgets[name]):>11}"
              f"  {100 * used[name] / size:5.1f} % of the region")
        if used[name] > budgets[name]:
            failures.append(f"{labels[name]} uses {used[name]} bytes, over its budget of {budgets[name]}")
    print(f"  stack headroom {kb(headroom)} (DTCM above .bss, stack top 0x{stack_top:08x}), "
          f"linker reserve {kb(reserve)}, required {kb(a.stack_min)}")
    if headroom < a.stack_min:
        failures.append(f"stack headroom {headroom} bytes is below the reserve of {a.stack_min}")
    for f in failures:
        print(f"size report: FAILED: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
