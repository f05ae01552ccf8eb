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

# Until the web app exists this runs the pipeline's demo with the shipped model: the example
# sketches (clean and doodle-style) become 3D garments, and eight procedural garments are made
# with their UDF samples and sketches, with a contact sheet of them.
run: venv
	$(BIN)/sketch2cloth generate examples/*.png --out-dir runs/demo/generated --format obj
	$(BIN)/sketch2cloth dataset build --out runs/demo/data --count 8
	$(BIN)/sketch2cloth dataset preview runs/demo/data --out runs/demo/preview.png
	@echo "Generated garments: runs/demo/generated/*.obj; data set contact sheet: runs/demo/preview.png"

test: venv
	$(BIN)/pytest -q

lint: venv
	$(BIN)/ruff check backend tests benchmarks

bench: venv
	$(BIN)/python benchmarks/dataset_throughput.py

clean:
	rm -rf $(VENV) runs .pytest_cache
