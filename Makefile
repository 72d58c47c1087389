# Two commands do all the setup on a fresh machine:
#   make run   creates .venv, installs kicksim, runs the main study (experiments/game_vs_challenge.toml)
#   make test  installs the test dependencies and runs the whole suite
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
MAIN_EXPERIMENT ?= experiments/game_vs_challenge.toml

.PHONY: run test test-fast bench lint format typecheck notebooks readme-figure kick-data clean

# the game loop's modules, compiled at install (kicksim/compiled.py): an edit to one reinstalls,
# which compiles it again (until then kicksim runs all of them from source, and warns)
COMPILED_SOURCES := $(shell sed -n 's/^    "kicksim\.\([a-z_.]*\)",$$/\1/p' kicksim/compiled.py | sed 's|\.|/|g; s|^|kicksim/|; s|$$|.py|')

# installs kicksim editable; setup.py compiles the game loop with mypyc when it can (a C compiler;
# about 2 minutes), KICKSIM_COMPILE=0 skips that (the same numbers, slower)
$(VENV)/.installed: pyproject.toml setup.py kicksim/compiled.py $(COMPILED_SOURCES)
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), "kicksim needs Python 3.11 (pybullet wheels stop at 3.11); set PYTHON=/path/to/python3.11"'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	@$(BIN)/python -c 'from kicksim.compiled import compiled_status as s; print("kicksim game loop:", s())'
	@touch $@

# the dev extras without reinstalling kicksim (which would compile it again)
$(VENV)/.installed-dev: $(VENV)/.installed
	$(BIN)/python -c 'import tomllib; print("\n".join(tomllib.load(open("pyproject.toml", "rb"))["project"]["optional-dependencies"]["dev"]))' > $(VENV)/dev-requirements.txt
	$(BIN)/python -m pip install --quiet -r $(VENV)/dev-requirements.txt
	@touch $@

run: $(VENV)/.installed
	$(BIN)/kicksim run $(MAIN_EXPERIMENT)

test: $(VENV)/.installed-dev
	$(BIN)/ruff check kicksim tests benchmarks
	$(BIN)/ruff format --check kicksim tests benchmarks
	$(BIN)/python -m mypy
	$(BIN)/python -m pytest

test-fast: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -m "not sim and not slow"

bench: $(VENV)/.installed-dev
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

lint: $(VENV)/.installed-dev
	$(BIN)/ruff check kicksim tests benchmarks
	$(BIN)/ruff format --check kicksim tests benchmarks

# rewrites the code in the project's format (ruff format, configured in pyproject.toml)
format: $(VENV)/.installed-dev
	$(BIN)/ruff format kicksim tests benchmarks

# mypy, configured in pyproject.toml ([tool.mypy]); `make test` runs it too
typecheck: $(VENV)/.installed-dev
	$(BIN)/python -m mypy

# executes every notebook in notebooks/ top to bottom, in memory (outputs are never written back:
# the notebooks stay committed without outputs; each makes its own run in a temporary folder)
notebooks: $(VENV)/.installed-dev
	$(BIN)/python -m pytest tests/notebooks -q

# docs/study_success.png, the README's figure: the main study at its own size, into build/
readme-figure: $(VENV)/.installed
	rm -rf build/readme-run
	$(BIN)/kicksim run $(MAIN_EXPERIMENT) --out build/readme-run --jobs 2 --no-progress --no-summary
	$(BIN)/kicksim report build/readme-run --format md
	cp build/readme-run/report/success.png docs/study_success.png

# every shipped calibration, envelope and kick model, made anew on the current physics (about 20
# minutes on 2 cores; docs/calibration.md "Results as shipped"). It writes configs/ on purpose.
SURFACES := competition_carpet thick_carpet hard_felt
kick-data: $(VENV)/.installed
	KICKSIM_DATA_DIR=$(CURDIR)/configs $(BIN)/kicksim kick --envelope --write --jobs 2 --plot docs/envelope_competition_carpet.png
	@for s in $(SURFACES); do \
	  export KICKSIM_DATA_DIR=$(CURDIR)/configs; set -x; \
	  $(BIN)/kicksim calibrate --surface $$s --jobs 2 && \
	  $(BIN)/kicksim calibrate --surface $$s --kick side --jobs 2 && \
	  $(BIN)/kicksim fit-kick-model --surface $$s --validate --jobs 2 --repeats 3 --validate-repeats 16 --dx-fractions 0,0.5,0.75,1 && \
	  $(BIN)/kicksim fit-kick-model --surface $$s --kick side --jobs 2 && \
	  $(BIN)/kicksim calibrate --verify --surface $$s --jobs 2 || exit 1; set +x; \
	done

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis .ruff_cache
	find kicksim -name '*.so' -delete
	rm -f kicksim__mypyc*.so kicksim/compiled.json
