# Quick start (fresh Debian with Rust and Python 3.11):
#   make demo   - the main job (set-up included)
#   make test   - every test (set-up included)

PYTHON_BOOT ?= python3
VENV        := .venv
PY          := $(VENV)/bin/python
# bindgen (through fmi-sys) needs libclang: the PyPI wheel in the venv carries it,
# but not clang's own headers, which gcc provides.
export LIBCLANG_PATH := $(CURDIR)/$(VENV)/lib/python3.11/site-packages/clang/native
export BINDGEN_EXTRA_CLANG_ARGS := -I$(shell gcc -print-file-name=include)

FMU := target/fmu/QuadrupedCpg.fmu

.PHONY: setup demo test test-rust test-python fmu bench clean

$(VENV)/.installed: requirements.txt
	$(PYTHON_BOOT) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $@

setup: $(VENV)/.installed

demo: setup
	cargo run --release --quiet --example demo

test: test-rust

test-rust: setup
	cargo test --release

bench: setup
	cargo bench --bench controller_step

clean:
	cargo clean
	rm -rf $(VENV) results
