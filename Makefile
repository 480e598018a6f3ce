# Developer and CI entry points. Everything Python lives in $(VENV); the Rust
# side shares target/release between `cargo test --release`, `cargo bench`
# and `maturin develop --release`, so only the first build is slow.

VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.stamp
CARGO  ?= cargo

.PHONY: venv build test fuzz wheel-check demo bench clean distclean

venv: $(STAMP)

# Redone only when pyproject.toml changes. dask[distributed] and pandas are included
# because the tests of the dask backend and of the to_pandas tables need them; zarr for the
# chunked study stores (a dependency of the package).
$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q -U pip
	$(PY) -m pip install -q maturin numpy scipy matplotlib tqdm pint hypothesis pytest mpmath "dask[distributed]" pandas "zarr>=3"
	touch $@

# Builds the extension (feature "python") and installs the package into the venv
# (editable: python/ is used in place, the .so is put into python/planetmodes/).
build: $(STAMP)
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH \
		$(VENV)/bin/maturin develop --release

test: build
	$(CARGO) test --release
	$(PY) -m pytest -q
	$(MAKE) --no-print-directory wheel-check

# The fuzzer of tests/test_fuzz.py with FUZZ_EXAMPLES random examples per test (make test
# runs a few deterministic ones). A failure prints the example and a reproduction blob.
FUZZ_EXAMPLES ?= 2000
fuzz: build
	PLANETMODES_FUZZ=$(FUZZ_EXAMPLES) $(PY) -m pytest -q tests/test_fuzz.py

# The wheel alone, in a fresh venv in a temporary folder (dependencies from the package
# index), imports and solves the example gear: see .ci/wheel-check.
wheel-check: $(STAMP)
	.ci/wheel-check $(PY)

demo: build
	$(VENV)/bin/planetmodes modes --example eritenel-parker-2009 --planets 4

bench: build
	$(CARGO) bench
	@if [ -f benches/compare.py ]; then $(PY) benches/compare.py; \
	else echo "benches/compare.py not present, skipped"; fi

clean:
	$(CARGO) clean
	rm -f python/planetmodes/_core*.so
	rm -rf .pytest_cache .hypothesis dist
	find . -name __pycache__ -type d -not -path './$(VENV)/*' -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
