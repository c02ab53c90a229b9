# Quick start:  make demo   (the main job)   |   make test   (the test-suite)
# Each target creates or reuses the project's virtual environment in .venv.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test fuzz bench lint venv clean docs reproduce

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "tetherdyn needs Python >= 3.11: run make PYTHON=/path/to/python3.11 ..."; exit 1; }
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/tetherdyn demo --overwrite

test: $(STAMP)
	$(PY) -m pytest -n 2 tests

# Property-based fuzzing of the scenario reader and model build: FUZZ_EXAMPLES mutated
# scenarios (default 10^5, about 3 minutes on 2 idle cores) in chunks of 5000, each with
# its own seed (FUZZ_SEED + chunk: reproducible; change FUZZ_SEED for new ground), over
# FUZZ_JOBS processes at low priority; each chunk prints how its examples ended.
FUZZ_EXAMPLES ?= 100000
FUZZ_SEED     ?= 0
FUZZ_JOBS     ?= 2
fuzz: $(STAMP)
	TETHERDYN_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) TETHERDYN_FUZZ_SEED=$(FUZZ_SEED) \
	  nice -n 10 $(PY) -m pytest -q -rP -n $(FUZZ_JOBS) -p no:cacheprovider tests/test_fuzz.py

bench: $(STAMP)
	$(PY) benchmarks/run_all.py

docs: $(STAMP)
	$(PY) scripts/docs_scenarios.py
	$(PY) scripts/docs_cli.py
	$(PY) scripts/validation.py
	$(PY) scripts/gallery.py
	$(PY) scripts/docs_api.py

reproduce: $(STAMP)
	$(VENV)/bin/tetherdyn reproduce --out tetherdyn-out/reproduce --overwrite

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks scripts

clean:
	rm -rf $(VENV) tetherdyn-out .pytest_cache
