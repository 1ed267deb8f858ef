"""Does teensy_loader_cli accept the .hex for a Teensy 4.1? Without a board it reads and range-
checks the whole file, prints 'Read "<file>": <n> bytes, <x>% usage', then stops at 'Unable to
open device' (exit status 1; without -w it does not wait). A file it rejects (bad records, or an
address outside the Teensy 4.1's 0x60000000..0x607BFFFF) gives 'error reading intel hex file'.
Passes when the loader read exactly the hex's data bytes and failed only for want of a board;
exits 77 (skipped) when teensy_loader_cli is not installed (Debian: teensy-loader-cli).

If a Teensy 4.1 in bootloader mode (button pressed) is connected, the loader programs it.

  loader_accepts.py <hex> [loader]
"""
import re
import shutil
import subprocess
import sys

import ihex


def main(argv):
    if not 1 <= len(argv) <= 2:
        print(__doc__)
        return 2
    hex_path = argv[0]
    loader = shutil.which(argv[1] if len(argv) > 1 else "teensy_loader_cli")
    if loader is None:
        print("SKIPPED: teensy_loader_cli not found (apt-get install teensy-loader-cli)")
        return 77
    run = subprocess.run([loader, "--mcu=TEENSY41", "-v", hex_path], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, timeout=60)
    out = run.stdout
    print(out, end="")
    if "error reading intel hex file" in out or "parse error" in out:
        print("loader rejected the hex")
        return 1
    read = re.search(r'Read "[^"]*": (\d+) bytes', out)
    if not read:
        print("loader did not report reading the hex")
        return 1
    expected = len(ihex.read(hex_path))
    if int(read.group(1)) != expected:
        print(f"loader read {read.group(1)} bytes, the hex holds {expected}")
        return 1
    if "Unable to open device" not in out:
        print("loader did not stop at the missing device: is a board connected?"
              if run.returncode == 0 else "loader failed for another reason")
        return 1
    print(f"loader accepted the hex ({expected} bytes); it stopped only for want of a board")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
