# Two commands do all set-up on a fresh machine (Python >= 3.11 with pip and venv; a C++17 compiler builds
# the compiled core, CMake comes from PyPI if missing; without a compiler the Python path is installed):
#   make jump   -> simulate the default vertical jump, outputs in out/jump/
#   make test   -> run the whole test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: jump test bench lint clean

$(STAMP): pyproject.toml CMakeLists.txt $(wildcard cpp/*.cpp cpp/*.hpp cpp/generated/*)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

jump: $(STAMP)
	$(BIN)/jumpbot jump --out out/jump --html out/jump/jump.html

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python -m benchmarks

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks scripts

clean:
	rm -rf $(VENV) out .pytest_cache
