#!/usr/bin/env python3
"""Raw seed inputs for the libFuzzer targets: a few random byte strings per target, the first
four bytes choosing each case of the target's top-level switch (fuzz::Input::range reads a
big-endian u32 modulo the count). Deterministic (fixed random seed). The committed corpora
fuzz/corpus/<target>/ are these, minimised by libFuzzer's merge (only inputs that add coverage
are kept); see fuzz/README.md.

    python3 fuzz/make_seeds.py OUT_DIR     # writes OUT_DIR/<target>/seed-<k>
"""
import os
import random
import sys

# target -> (number of cases of its first range(), seeds per case)
TARGETS = {"fuzz_dense_qp": (8, 1), "fuzz_controller": (4, 2), "fuzz_scale_factor": (4, 2),
           "fuzz_capi": (4, 2)}
LENGTHS = (128, 448)  # a short and a long input, alternating


def main(out):
    rng = random.Random(20261216)
    for target, (cases, per_case) in TARGETS.items():
        d = os.path.join(out, target)
        os.makedirs(d, exist_ok=True)
        k = 0
        for case in range(cases):
            for _ in range(per_case):
                n = LENGTHS[k % len(LENGTHS)]
                body = bytes(rng.randrange(256) for _ in range(n - 4))
                with open(os.path.join(d, f"seed-{k}"), "wb") as f:
                    f.write(case.to_bytes(4, "big") + body)
                k += 1


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "seeds")
