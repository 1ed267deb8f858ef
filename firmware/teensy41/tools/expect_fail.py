"""Runs a command that must fail: passes (0) only when it exits non-zero and its output matches a
regular expression, so that a test of a failure path fails for the wrong reason too. Exit status
77 (a skipped test) is passed through.

  expect_fail.py <regex> -- <command> [args...]
"""
import re
import subprocess
import sys


def main(argv):
    if len(argv) < 3 or argv[1] != "--":
        print(__doc__)
        return 2
    pattern, command = argv[0], argv[2:]
    run = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(run.stdout, end="")
    if run.returncode == 77:
        return 77
    if run.returncode == 0:
        print(f"expect_fail: the command succeeded; it had to fail with /{pattern}/")
        return 1
    if not re.search(pattern, run.stdout):
        print(f"expect_fail: exit status {run.returncode} but no output matches /{pattern}/")
        return 1
    print(f"expect_fail: failed as expected (exit status {run.returncode}, /{pattern}/ matched)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
