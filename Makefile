# Quick start (fresh Debian with Rust and Python 3.11):
#   make demo   - the main job (set-up included)
#   make test   - every test (set-up included)

PYTHON_BOOT ?= python3
VENV        := .venv
PY          := $(VENV)/bin/python
# bindgen (through fmi-sys) needs libclang: the PyPI wheel in the venv carries it,
# but not clang's own headers, which gcc provides.
# Recursive (=): resolved when a recipe runs, after the venv exists (by the shell: make's
# wildcard caches directories and would miss a venv made by this run); any Python 3 version.
export LIBCLANG_PATH = $(shell ls -d $(CURDIR)/$(VENV)/lib/python3*/site-packages/clang/native 2>/dev/null | head -n 1)
export BINDGEN_EXTRA_CLANG_ARGS := -I$(shell gcc -print-file-name=include)

FMU := target/fmu/QuadrupedCpg.fmu
# The FMU every target below builds first: with the Windows binary (fmu-all) whenever
# `make test`, test-windows or fmu-all is asked for, so that no target packs a Linux-only
# FMU over it in the same run; otherwise the Linux-only one (fmu), which is quicker.
FMU_RULE := $(if $(filter test test-windows fmu-all,$(MAKECMDGOALS)),fmu-all,fmu)
# Debian's packages for the Windows build (fmu/windows.py) and its test under Wine.
WINDOWS_BUILD_PACKAGES := rustc-web>=1.89 cargo-web rust-web-src gcc-mingw-w64-x86-64
WINDOWS_TEST_PACKAGES := wine wine64

.PHONY: setup demo test lint test-rust test-python test-valgrind test-windows fmu fmu-all native \
	model-description bench clean

$(VENV)/.installed: requirements.txt
	$(PYTHON_BOOT) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $@

setup: $(VENV)/.installed

# The main job: Fig. 2, experiment 1 (COG study) and the traversal of the hole,
# with the figures, CSVs, a GIF and results/report.md.
demo: setup $(FMU_RULE) native
	$(PY) -m cosim report --out results

test: lint test-rust test-python test-valgrind test-windows

# Format and lint gates: rustfmt, clippy (warnings are errors) and ruff (the Python package, its tests, the study scripts).
lint: setup
	cargo fmt --all --check
	cargo clippy --release --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check cosim tests studies

# The Rust tests load the packaged FMU (tests/fmu.rs): build it first.
test-rust: setup $(FMU_RULE)
	cargo test --release --workspace

test-python: setup $(FMU_RULE) native
	$(PY) -m pytest -q tests/python

# valgrind memcheck of a short fmpy run of the FMU (about a minute).
test-valgrind: setup $(FMU_RULE)
	tests/valgrind/run.sh

# The Windows DLL of the FMU under Wine, against the Linux library (tests/windows/run.py).
test-windows: setup fmu-all
	fmu/debian-packages.sh $(WINDOWS_TEST_PACKAGES)
	$(PY) tests/windows/run.py

# The co-simulation model's native foot contact (contact/; RobotParams.foot_contact_solver="linearized").
native: setup
	cargo build --release --quiet -p foot-contact

# target/fmu/QuadrupedCpg.fmu: binary, the committed modelDescription.xml, documentation.
fmu: setup
	$(PY) fmu/package.py

# The same FMU with binaries/win64/QuadrupedCpg.dll too (fmu/windows.py): cross-built by
# Debian's rustc-web with the target's std from source, cached in target/win64.
fmu-all: setup
	fmu/debian-packages.sh $(foreach p,$(WINDOWS_BUILD_PACKAGES),'$(p)')
	$(PY) fmu/package.py --win64

# Regenerates modelDescription.xml from the variable table in src/fmi2/variables.rs, then
# docs/variables.md (the variable reference) from modelDescription.xml.
model-description: setup
	UPDATE_MODEL_DESCRIPTION=1 cargo test --release --lib model_description
	$(PY) fmu/reference.py --write

# The co-simulation bench times this tree against issue 11's reference commit, checked
# out under target/ with an FMU built from its own sources (cosim/bench/timing.py).
BENCH_BASE_COMMIT := c9ab64f
BENCH_BASE := target/base-$(BENCH_BASE_COMMIT)

$(BENCH_BASE)/target/fmu/QuadrupedCpg.fmu:
	test -d $(BENCH_BASE)/cosim || git worktree add -f --detach $(BENCH_BASE) $(BENCH_BASE_COMMIT)
	ln -sfn $(CURDIR)/$(VENV) $(BENCH_BASE)/.venv
	cd $(BENCH_BASE) && $(CURDIR)/$(PY) fmu/package.py

bench: setup $(FMU_RULE) native $(BENCH_BASE)/target/fmu/QuadrupedCpg.fmu
	cargo bench --bench controller_step
	benches/callgrind.sh results/controller_bench.json
	$(PY) -m cosim bench --out results/bench.json

clean:
	cargo clean
	rm -rf $(VENV) results
