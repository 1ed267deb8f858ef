# mpc3 — top-level entry points. Each target does all its set-up on a fresh Debian 12 machine
# (run as root): system packages only when missing, a venv in .venv, `pip install .`.
#
#   make test   static analysis (lint), the Python package, C++ tests (host CTest, the same under
#               ASan+UBSan, then Cortex-M7 in QEMU), pytest, and a bounded, repeatable fuzzing run
#               (fuzz-smoke: each libFuzzer target a fixed number of executions from its seeds,
#               about a minute in all)
#   make lint   clang-tidy and cppcheck on include/ and src/, zero findings (tools/lint.sh; about
#               2 min on 2 idle cores)
#   make fuzz   the libFuzzer targets for longer (FUZZ_SECONDS each, default 600, or FUZZ_RUNS
#               executions each, FUZZ_JOBS processes at a time; fuzz/README.md)
#   make demo   the Python demo (python -m mpc3_c.demo) and the docking application: plots in out/
#   make montecarlo  the docking application's 500-run Monte Carlo campaign (out/docking/montecarlo)
#   make bench  mpc3 against DAQP, OSQP, quadprog and TinyMPC (from PyPI), native and Python
#               (docs/benchmarks.md; QUICK=1: fewer points)
#   make bench-m7  instructions per step and RAM in QEMU's Cortex-M7, mpc3 against DiscreteMpc and
#               OSQP's and TinyMPC's generated code (bench/m7/README.md; QUICK=1: the peers only)
#   make firmware  the Teensy 4.1 image (.hex), its size report and static checks (firmware/teensy41)
#   make build-times  compile time per translation unit of the last builds (COLD=1: a cold build first)
#   make clean  build trees and caches (make distclean also removes .venv)

SHELL       := /bin/bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := test
.DELETE_ON_ERROR:
MAKEFLAGS   += --no-builtin-rules

ROOT        := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
PYTHON      ?= python3
VENV        := $(ROOT)/.venv
VPY         := $(VENV)/bin/python
BUILD_DIR   ?= $(ROOT)/build
JOBS        ?= 2

# clang and its runtime libraries (libFuzzer; Debian 12's clang only recommends them) build the
# fuzzers (fuzz/README.md); clang-tidy and cppcheck are make lint's.
APT_PACKAGES := cmake g++ ninja-build ccache pkg-config libeigen3-dev libccd-dev \
  gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib \
  qemu-system-arm teensy-loader-cli clang libclang-rt-14-dev clang-tidy cppcheck
PY_PACKAGES  := numpy scipy cffi matplotlib pytest quadprog daqp osqp scikit-build-core ninja \
  tqdm dask distributed hypothesis

export DEBIAN_FRONTEND := noninteractive
export PIP_DISABLE_PIP_VERSION_CHECK := 1
export PIP_NO_INPUT := 1
# ccache: paths under the repository are hashed relative to it, so a fresh clone elsewhere (CI) and
# repeated `pip install .` hit the cache.
export CCACHE_BASEDIR := $(ROOT)
export CCACHE_NOHASHDIR := 1
# ccache keys on the compiler's name too (c++ and g++ miss each other): name it the same way in
# the wheel build (_skbuild/) and the C++ test build (build/) so that they share objects.
ifeq ($(origin CXX),default)
CXX := g++
endif
export CXX
export CMAKE_CXX_COMPILER_LAUNCHER := ccache
export CMAKE_C_COMPILER_LAUNCHER := ccache
export MPLBACKEND ?= Agg

.PHONY: test demo montecarlo bench bench-m7 firmware build-times clean distclean system venv install cpp-test m7-test py-test \
  cpp-asan-test fuzz fuzz-smoke $(FUZZ_SMOKE) fuzz-build lint

# lint first: it needs no build and fails fastest; the venv is made beside it (pip unpacking
# wheels is mostly I/O). pytest and the fuzzing runs use one core each, so they run side by side
# at the end (outputs kept apart, each shown when it ends).
test:
	@$(MAKE) --no-print-directory -j2 --output-sync=target lint venv
	@$(MAKE) --no-print-directory install cpp-test cpp-asan-test m7-test
	@$(MAKE) --no-print-directory -j2 --output-sync=target py-test fuzz-smoke

# The plots of the controller (out/), then the docking application (out/docking/): one run and
# a 20-run campaign of the paper's scene, the same without keep-out (it collides), the goal behind
# a face, and two chasers (docs/docking.md).
demo: install
	cd "$(ROOT)" && "$(VPY)" -m mpc3_c.demo
	cd "$(ROOT)" && "$(VPY)" -m mpc3_c.docking --runs 20 --workers $(JOBS) --out out/docking/paper
	cd "$(ROOT)" && "$(VPY)" -m mpc3_c.docking --no-keepout --out out/docking/no_keepout
	cd "$(ROOT)" && "$(VPY)" -m mpc3_c.docking --scenario behind_face --out out/docking/behind_face
	cd "$(ROOT)" && "$(VPY)" -m mpc3_c.docking --agents 2 --out out/docking/two_chasers

# The paper's 500-run Monte Carlo campaign of the docking (docs/docking.md), 5-10 min on 2 cores.
montecarlo: install
	cd "$(ROOT)" && "$(VPY)" -m mpc3_c.docking --runs 500 --workers $(JOBS) --out out/docking/montecarlo

# mpc3 against its peers (DAQP, OSQP, quadprog, TinyMPC from PyPI at benchmark time), native and
# through Python, in one run (bench/README.md). QUICK=1: fewer points, steps and repetitions.
bench: install
	BUILD_DIR="$(BUILD_DIR)/bench" JOBS=$(JOBS) "$(ROOT)/bench/run.sh" $(if $(QUICK),--quick)

# Guest instructions (not cycles) per step and RAM on the emulated Cortex-M7: mpc3, DiscreteMpc,
# OSQP's and TinyMPC's generated code (bench/m7/README.md). QUICK=1: the peer comparison only.
bench-m7: system venv
	BUILD_DIR="$(BUILD_DIR)/m7-bench$(if $(QUICK),-quick)" JOBS=1 PLOTS=1 \
	  $(if $(QUICK),PEERS_M7="10 40 60" TINY_M7="10 40 640") "$(ROOT)/bench/m7/run.sh" \
	  $(if $(QUICK),$(BENCH_M7_QUICK))

BENCH_M7_QUICK := -DMPC3_M7_BENCH_CONTROLLERS="3:3:double;3:3:double:10;3:3:double:40;8:6:double" \
  -DMPC3_M7_BENCH_DISCRETE="10:3:double;40:3:double;80:3:double" -DMPC3_M7_BENCH_KEEPOUT=""

# The Teensy 4.1 image, not run here (firmware/teensy41/README.md): the cross build of the firmware
# alone, its size report (the link fails when a budget is exceeded), the static checks of the ELF
# and .hex, and teensy_loader_cli's parse of the .hex.
firmware: system
	cmake -S "$(ROOT)" -B "$(BUILD_DIR)/teensy41" -G Ninja \
	  -DCMAKE_TOOLCHAIN_FILE="$(ROOT)/toolchains/cortex-m7.cmake" -DMPC3_BUILD_TESTS=OFF
	cmake --build "$(BUILD_DIR)/teensy41" -j$(JOBS)
	cmake --build "$(BUILD_DIR)/teensy41" --target mpc3_teensy41_size
	ctest --test-dir "$(BUILD_DIR)/teensy41" -j$(JOBS) --output-on-failure
	@echo "hex: $(BUILD_DIR)/teensy41/firmware/teensy41/mpc3_teensy41.hex"

# Compile time per translation unit from the Ninja logs of _skbuild/ and build/ (tools/).
build-times: system
	"$(PYTHON)" "$(ROOT)/tools/build_times.py" $(if $(COLD),--cold --jobs $(JOBS))

# ---- set-up -------------------------------------------------------------------------------
# Debian packages: `apt-get update` once and `apt-get install` only when something is missing.
system:
	@missing=""; \
	for p in $(APT_PACKAGES); do \
	  dpkg -s "$$p" >/dev/null 2>&1 || missing="$$missing $$p"; \
	done; \
	if ! command -v "$(PYTHON)" >/dev/null 2>&1; then missing="$$missing python3 python3-venv"; \
	elif ! "$(PYTHON)" -c 'import venv, ensurepip' >/dev/null 2>&1; then missing="$$missing python3-venv"; fi; \
	if [ -z "$$missing" ]; then echo "system packages: all present"; exit 0; fi; \
	echo "system packages missing:$$missing"; \
	if [ "$$(id -u)" -eq 0 ]; then sudo=""; \
	elif command -v sudo >/dev/null 2>&1; then sudo="sudo -n"; \
	else echo "error: need root (or sudo) to install:$$missing" >&2; exit 1; fi; \
	command -v apt-get >/dev/null 2>&1 || { echo "error: apt-get not found; install:$$missing" >&2; exit 1; }; \
	$$sudo apt-get update; \
	$$sudo apt-get install -y --no-install-recommends $$missing

# The venv and the PyPI packages, each installed only when missing.
venv: system
	@if [ ! -x "$(VPY)" ]; then \
	  echo "creating $(VENV)"; \
	  "$(PYTHON)" -m venv "$(VENV)"; \
	fi; \
	missing=$$("$(VPY)" -c "$$PY_MISSING" $(PY_PACKAGES)); \
	if [ -n "$$missing" ]; then \
	  echo "PyPI packages missing: $$missing"; \
	  "$(VPY)" -m pip install $$missing; \
	else echo "PyPI packages: all present"; fi

# Prints those of its arguments (PyPI names) that are not installed in the running Python.
export PY_MISSING := import sys, re, importlib.metadata as m; \
  norm = lambda s: re.sub(r"[-_.]+", "-", s or "").lower(); \
  have = {norm(d.metadata["Name"]) for d in m.distributions()}; \
  print(" ".join(p for p in sys.argv[1:] if norm(p) not in have))

# The Python package: scikit-build-core builds libmpc3_c.so with CMake (MPC3_BUILD_TESTS=OFF from
# pyproject.toml) and installs it with mpc3.h inside the package. No build isolation: the venv
# already holds scikit-build-core and ninja, and a fixed build dir (_skbuild/) plus ccache (CMake
# reads CMAKE_CXX_COMPILER_LAUNCHER from the environment, exported above) keep a rebuild fast.
install: venv
	cd "$(ROOT)" && "$(VPY)" -m pip install --no-build-isolation .

# ---- tests --------------------------------------------------------------------------------
# The C++ tests need only the header-only core: the C API library is built once, by pip.
# Warnings are errors here (MPC3_WERROR, off for pip users): the host build stays warning-free.
cpp-test: system
	cmake -S "$(ROOT)" -B "$(BUILD_DIR)" -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DMPC3_BUILD_C_API=OFF -DMPC3_BUILD_BENCHMARKS=OFF \
	  -DMPC3_WERROR=ON
	cmake --build "$(BUILD_DIR)" -j$(JOBS)
	ctest --test-dir "$(BUILD_DIR)" -j$(JOBS) --output-on-failure

# The same host C++ tests under AddressSanitizer and UndefinedBehaviorSanitizer: any finding
# aborts its test. -O1 and line tables only (-g1; full -g made 135 MB objects) keep the build and
# the runs short. clang, not gcc: its sanitized build took 301 s of CPU here against gcc's 426 s
# (the tests then run 41 s against 27 s), and a second compiler's -Werror sees the tests too. The
# installed-package test is left out: it builds examples/ without them.
SAN_FLAGS := -O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
cpp-asan-test: system
	cmake -S "$(ROOT)" -B "$(BUILD_DIR)/asan" -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_CXX_FLAGS="$(SAN_FLAGS)" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
	  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DMPC3_BUILD_C_API=OFF -DMPC3_BUILD_BENCHMARKS=OFF \
	  -DMPC3_WERROR=ON
	cmake --build "$(BUILD_DIR)/asan" -j$(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir "$(BUILD_DIR)/asan" -j$(JOBS) --output-on-failure -E find_package_consumer

# The same C++ tests built for the Cortex-M7 and run in QEMU mps2-an500 (firmware/qemu/README.md).
m7-test: system
	cmake -S "$(ROOT)" -B "$(BUILD_DIR)/m7" -G Ninja \
	  -DCMAKE_TOOLCHAIN_FILE="$(ROOT)/toolchains/cortex-m7.cmake"
	cmake --build "$(BUILD_DIR)/m7" -j$(JOBS)
	ctest --test-dir "$(BUILD_DIR)/m7" -j$(JOBS) --output-on-failure

py-test: install
	cd "$(ROOT)" && "$(VPY)" -m pytest tests/py -q -rP

# ---- static analysis (docs/robustness.md, "Static analysis") ----------------------------------
# clang-tidy (.clang-tidy) and cppcheck (tools/cppcheck-suppressions.txt) on include/ and src/
# through a configure of the C API at a reduced size grid plus a unit with every header
# (tools/lint.sh); any finding fails. It prints the time it took.
lint: system
	JOBS=$(JOBS) "$(ROOT)/tools/lint.sh" "$(BUILD_DIR)/lint"

# ---- fuzzing (fuzz/README.md) ---------------------------------------------------------------
# libFuzzer needs clang; each target runs from its seed corpus in fuzz/corpus/<target>/ (fuzz/run.sh).
# fuzz-smoke starts from the seeds alone each time (a fresh scratch corpus, a fixed libFuzzer seed
# and number of executions: it repeats exactly), each target about 15 s here (its executions per
# second differ 20-fold: the controller target configures two controllers per input), one rule
# per target so that make -j runs them side by side; fuzz goes on from what earlier long runs
# found ($(BUILD_DIR)/fuzz/runs/), with random seeds.
# A property failure or sanitizer finding fails the target.
FUZZERS       := fuzz_dense_qp fuzz_controller fuzz_scale_factor fuzz_capi
FUZZ_SMOKE_RUNS_fuzz_dense_qp     := 40000
FUZZ_SMOKE_RUNS_fuzz_controller   := 6000
FUZZ_SMOKE_RUNS_fuzz_scale_factor := 50000
FUZZ_SMOKE_RUNS_fuzz_capi         := 10000
FUZZ_SMOKE    := $(addprefix fuzz-smoke-,$(FUZZERS))
FUZZ_SECONDS  ?= 600
FUZZ_JOBS     ?= 1
FUZZ_BUDGET   := $(if $(FUZZ_RUNS),$(FUZZ_RUNS),$(FUZZ_SECONDS)s)

fuzz-build: system
	cmake -S "$(ROOT)" -B "$(BUILD_DIR)/fuzz" -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_CXX_COMPILER=clang++ -DMPC3_BUILD_FUZZERS=ON -DMPC3_BUILD_TESTS=OFF \
	  -DMPC3_BUILD_C_API=OFF -DMPC3_BUILD_BENCHMARKS=OFF -DMPC3_WERROR=ON
	cmake --build "$(BUILD_DIR)/fuzz" -j$(JOBS) --target $(FUZZERS)

fuzz-smoke: $(FUZZ_SMOKE)
$(FUZZ_SMOKE): fuzz-smoke-%: fuzz-build
	rm -rf "$(BUILD_DIR)/fuzz/smoke/$*"
	"$(ROOT)/fuzz/run.sh" "$(BUILD_DIR)/fuzz" $* $(FUZZ_SMOKE_RUNS_$*) "$(BUILD_DIR)/fuzz/smoke/$*" 1

fuzz: fuzz-build
	for t in $(FUZZERS); do \
	  FUZZ_JOBS=$(FUZZ_JOBS) "$(ROOT)/fuzz/run.sh" "$(BUILD_DIR)/fuzz" $$t $(FUZZ_BUDGET) "$(BUILD_DIR)/fuzz/runs/$$t"; \
	done

# ---- cleaning -----------------------------------------------------------------------------
clean:
	rm -rf "$(BUILD_DIR)" "$(ROOT)/_skbuild" "$(ROOT)/out" "$(ROOT)/dist" "$(ROOT)"/*.egg-info \
	  "$(ROOT)/.pytest_cache" "$(ROOT)/.hypothesis"
	find "$(ROOT)" -path "$(VENV)" -prune -o -name __pycache__ -type d -print0 | xargs -0 rm -rf

distclean: clean
	rm -rf "$(VENV)"
