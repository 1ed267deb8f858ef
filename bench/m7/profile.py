#!/usr/bin/env python3
"""Where an M7 image's instructions go: guest instructions per mpc3 function, exact.

    python3 bench/m7/profile.py build/m7/tests/m7/m7_guard_ctl_3_3.elf [--top 25]
    python3 bench/m7/profile.py ELF --lines BlockQp   # per source line of the functions named so

Runs the image once in QEMU (mps2-an500, -icount shift=0) with the translation and execution
logs on (-d in_asm,exec,nochain: every translated block's instructions, and every execution of
a block), counts how often each guest instruction ran, and charges each instruction to the
innermost mpc3:: function of its inline chain (arm-none-eabi-addr2line -i; Eigen's code is
charged to the mpc3 function it was inlined into). The image needs debug information (-g, which
does not change the code: m7_guard_ctl_3_3 has it). The whole run is counted: configure(), the
warm and the cold pass. The log is large (about 300 MB for the guard image) and is deleted.
"""
import argparse
import collections
import os
import subprocess
import tempfile

QEMU = ["qemu-system-arm", "-machine", "mps2-an500", "-cpu", "cortex-m7", "-nographic",
        "-serial", "null", "-monitor", "none", "-semihosting-config", "enable=on,target=native",
        "-icount", "shift=0"]


def executed_instructions(log_path):
    """Guest address -> executions. A block's instructions are listed when it is translated
    ("IN:" then one line per instruction), and its first execution follows at once, which
    names the host block ("Trace 0: 0x<host> [...]") that later executions name again."""
    blocks, pending, listing = {}, None, None
    count = collections.Counter()
    with open(log_path, errors="replace") as f:
        for line in f:
            if line.startswith("IN:"):
                pending = listing = []
            elif listing is not None and line.startswith("0x"):
                listing.append(int(line.split(":")[0], 16))
            elif line.startswith("Trace"):
                listing = None
                host = line.split()[2]
                if pending is not None:
                    blocks[host], pending = pending, None
                for a in blocks.get(host, ()):
                    count[a] += 1
    return count


def functions(elf, addresses):
    """Guest address -> (the innermost mpc3:: function of its inline chain, else the innermost;
    the source line of that chain's innermost frame, file:line)."""
    out = subprocess.run(["arm-none-eabi-addr2line", "-a", "-f", "-C", "-i", "-e", elf]
                         + [hex(a) for a in addresses], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    names, address, frames, lines = {}, None, [], []

    def close():
        if address is not None:
            name = next((f for f in frames if f.startswith("mpc3::")), frames[0] if frames else "??")
            names[address] = (name.split("(")[0], lines[0] if lines else "??")

    for line in out:
        if line.startswith("0x"):
            close()
            address, frames, lines = int(line, 16), [], []
        elif line.startswith("/") or line.startswith("??:"):
            lines.append(os.path.basename(line.split(" ")[0]))  # file:line of the frame above
        elif line:
            frames.append(line)  # function lines alternate with file:line lines
    close()
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("elf")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--lines", metavar="NAME",
                    help="instructions per source line instead, of the functions whose name contains NAME")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "trace.log")
        subprocess.run(QEMU + ["-d", "in_asm,exec,nochain", "-D", log, "-kernel", args.elf],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        count = executed_instructions(log)
    names = functions(args.elf, sorted(count))
    if args.lines:
        per_line = collections.Counter()
        for a, c in count.items():
            name, line = names.get(a, ("??", "??"))
            if args.lines in name:
                per_line[line] += c
        print(f"{sum(per_line.values()):,} guest instructions in functions named *{args.lines}*")
        for line, c in per_line.most_common(args.top):
            print(f"{c:13,}  {line}")
        return
    per = collections.Counter()
    for a, c in count.items():
        per[names.get(a, ("??", ""))[0]] += c
    total = sum(per.values())
    ours = sum(c for n, c in per.items() if n.startswith("mpc3::"))
    print(f"{total:,} guest instructions, {ours:,} in mpc3 functions")
    print(f"{'instructions':>13} {'of mpc3':>8}  function")
    for name, c in per.most_common():
        if name.startswith("mpc3::") and args.top > 0:
            print(f"{c:13,} {100 * c / ours:7.1f}%  {name[:100]}")
            args.top -= 1


if __name__ == "__main__":
    main()
