# The two commands of the README:  `make run`  and  `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
TORCH  := torch==2.13.0

.PHONY: venv run test lint bench clean

# The virtual environment of conventions.md. torch is installed first, pinned to the CPU build
# (a bare `torch` requirement would pull a CUDA build of several GB), then the project itself.
$(BIN)/sketch2cloth: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet $(TORCH)
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

venv: $(BIN)/sketch2cloth

# Until the web app exists this runs the pipeline's demo: eight procedural garments with their
# UDF samples and sketches, and a contact sheet of what was made.
run: venv
	$(BIN)/sketch2cloth dataset build --out runs/demo --count 8
	$(BIN)/sketch2cloth dataset preview runs/demo --out runs/demo/preview.png
	@echo "Demo data set in runs/demo; contact sheet: runs/demo/preview.png"

test: venv
	$(BIN)/pytest -q

lint: venv
	$(BIN)/ruff check backend tests benchmarks

bench: venv
	$(BIN)/python benchmarks/dataset_throughput.py

clean:
	rm -rf $(VENV) runs .pytest_cache
