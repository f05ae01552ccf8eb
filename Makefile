# The two commands of the README:  `make run`  and  `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
TORCH  := torch==2.13.0

.PHONY: venv frontend run demo test lint bench clean

# The virtual environment of conventions.md. torch is installed first, pinned to the CPU build
# (a bare `torch` requirement would pull a CUDA build of several GB), then the project itself.
$(BIN)/sketch2cloth: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet $(TORCH)
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

venv: $(BIN)/sketch2cloth

# The web app (frontend/, Angular): its packages exactly as package-lock.json pins them, then
# the production build in frontend/dist/browser, which `sketch2cloth serve` serves. Each step
# runs again only when what it is made from changed.
FRONTEND := frontend
NG       := cd $(FRONTEND) && NG_CLI_ANALYTICS=false ./node_modules/.bin/ng
WEB_APP  := $(FRONTEND)/dist/browser/index.html
WEB_SRC  := $(shell find $(FRONTEND)/src $(FRONTEND)/public -type f) \
            $(addprefix $(FRONTEND)/,angular.json tsconfig.json tsconfig.app.json)

$(FRONTEND)/node_modules/.package-lock.json: $(FRONTEND)/package.json $(FRONTEND)/package-lock.json
	cd $(FRONTEND) && npm ci --no-audit --no-fund
	touch $@

$(WEB_APP): $(FRONTEND)/node_modules/.package-lock.json $(WEB_SRC)
	$(NG) build
	touch $@

frontend: $(WEB_APP)

# The app: Sketch Pad and Model Viewer at http://127.0.0.1:5000 with the shipped model.
run: venv frontend
	$(BIN)/sketch2cloth serve

# The pipeline's demo with the shipped model: the example sketches (clean and doodle-style)
# become 3D garments, and eight procedural garments are made with their UDF samples and
# sketches, with a contact sheet of them.
demo: venv
	$(BIN)/sketch2cloth generate examples/*.png --out-dir runs/demo/generated --format obj
	$(BIN)/sketch2cloth dataset build --out runs/demo/data --count 8
	$(BIN)/sketch2cloth dataset preview runs/demo/data --out runs/demo/preview.png
	@echo "Generated garments: runs/demo/generated/*.obj; data set contact sheet: runs/demo/preview.png"

# The browser the web app's tests drive: Debian's chromium (as root it is installed here; a user
# is told the command).
CHROMIUM := /usr/bin/chromium
$(CHROMIUM):
	@if [ "$$(id -u)" = 0 ]; then \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; \
	else echo "The browser tests need Debian's chromium: sudo apt-get install -y chromium" >&2; \
	  exit 1; fi

# The web app's tests (Vitest through tests/frontend, the browser tests in tests/e2e) must run
# here, never skip.
test: venv frontend $(CHROMIUM)
	SKETCH2CLOTH_REQUIRE_BROWSER=1 $(BIN)/pytest -q

lint: venv
	$(BIN)/ruff check backend tests benchmarks

bench: venv
	$(BIN)/python benchmarks/dataset_throughput.py

clean:
	rm -rf $(VENV) runs .pytest_cache $(FRONTEND)/node_modules $(FRONTEND)/dist $(FRONTEND)/.angular
