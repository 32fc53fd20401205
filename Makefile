# The two set-up commands of the README: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv demo test test-nojit validate bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/molstress demo --out demo-output

test: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

# The cheap tests again with numba switched off: catches Python errors that compiled code hides.
test-nojit: $(STAMP)
	NUMBA_DISABLE_JIT=1 $(PY) -m pytest -q -m nojit

validate: $(STAMP)
	$(PY) -m pytest -q -m slow

bench: $(STAMP)
	$(PY) benchmarks/bench_kernel_fields.py
	$(PY) benchmarks/bench_schemes.py
	$(PY) benchmarks/bench_report.py
	$(PY) benchmarks/bench_io.py

clean:
	rm -rf $(VENV) demo-output .pytest_cache
