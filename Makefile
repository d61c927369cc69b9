# sb3_hmcd developer commands. Two entry points for users: `make train` and `make test`.
PYTHON ?= python3.11
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
TORCH_VERSION ?= 2.13.0
STAMP  := $(VENV)/.installed-dev

export WANDB_MODE ?= offline
export WANDB_SILENT ?= true

.PHONY: install install-dev train episode report test test-slow docs lint typecheck bench device-wheels clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# torch pinned, so that the project's torch range resolves to the CPU build on local disk. pip byte-compiles what
# it installs on one core; compiling the environment afterwards on every core takes about half as long (files
# that do not compile, e.g. a newer Python's syntax in torch's tests, stay uncompiled, as pip leaves them).
COMPILE := $(PY) -c "import compileall, sysconfig; compileall.compile_dir(sysconfig.get_path('purelib'), quiet=2, workers=0)"

$(VENV)/.installed: $(VENV)/bin/python pyproject.toml
	$(PIP) install --quiet --no-compile torch==$(TORCH_VERSION) -e .
	$(COMPILE)
	touch $@

$(STAMP): $(VENV)/.installed
	$(PIP) install --quiet --no-compile -e ".[dev]"
	$(COMPILE)
	touch $@

install: $(VENV)/.installed

install-dev: $(STAMP)

# The main job: train HMCD through rl_zoo3 (about 5 min on 2 CPU cores), compare with the references, plot.
train: $(VENV)/.installed
	$(PY) -m experiments train

# One episode of the default scenario with random UAV actions (a quick look at the physics).
episode: $(VENV)/.installed
	$(PY) -m experiments episode

# docs/results.md, docs/figures/ and the README's headline table from the result files under results/ (no training).
report: $(VENV)/.installed
	$(PY) -m experiments report --docs docs
	$(PY) -m experiments headline

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy
	$(PY) -m pytest -n 2 --durations=15

test-slow: $(STAMP)
	$(PY) -m pytest -m slow --durations=15

# The documentation site in docs/_build/html (docs/conf.py): pages, tutorials (not executed) and the API
# reference, rebuilt from scratch; any warning, e.g. a broken cross-reference, fails it.
docs: $(STAMP)
	rm -rf docs/api/generated
	MPLBACKEND=Agg $(PY) -m sphinx -b html -E -W --keep-going -j auto docs docs/_build/html

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

typecheck: $(STAMP)
	$(PY) -m mypy

bench: $(STAMP)
	$(PY) -m benchmarks.run_all

# Wheels for benchmarks/device/check.sh on a machine with torch but no network (Python 3.12 there).
DEVICE_WHEELS ?= stable-baselines3==2.9.2 gymnasium==1.4.0 farama-notifications==0.0.6
device-wheels: $(VENV)/bin/python
	$(PIP) download --quiet --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
		--platform manylinux_2_28_x86_64 --platform manylinux2014_x86_64 -d .whl $(DEVICE_WHEELS)

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache logs runs wandb outputs docs/_build docs/api/generated
