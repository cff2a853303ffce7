# Two commands: `make walk` (main job: Talos walk in MuJoCo) and `make test`.
# Both create .venv and install the project on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# one pytest worker per core; a module's tests stay on one worker, the slow ones start first
# (tests/conftest.py). `make test XDIST=` runs the suite in one process.
XDIST ?= -n auto --dist loadgroup --no-loadscope-reorder
# Byte code is cached in __pycache__ even where the environment sets PYTHONDONTWRITEBYTECODE: without it
# every pytest worker re-rewrites the test modules' asserts (about 4 s of CPU per worker) and every fresh
# interpreter (notebook kernel, CLI process, pool worker) recompiles the project's modules.
unexport PYTHONDONTWRITEBYTECODE

.PHONY: walk test lint bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

walk: $(STAMP)
	$(VENV)/bin/saddlewalk walk $(ARGS)

# numba's on-disk kernel cache, compiled once before the pytest workers start (controller/walk/warm.py);
# again only when a kernel file changes
KERNELS := controller/wbc/kernels.py controller/mpc/step_kernels.py controller/mpc/knots.py \
	controller/mpc/active_set.py reference/_kernels.py robots/contacts.py
KERNEL_STAMP := $(VENV)/.kernels-warm

$(KERNEL_STAMP): $(STAMP) $(KERNELS)
	$(PY) -m controller.walk.warm
	touch $(KERNEL_STAMP)

test: $(STAMP) $(KERNEL_STAMP)
	bash .ci/ensure_chromium.sh
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q $(XDIST) $(PYTEST_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	for b in bench/*.py; do echo "== $$b"; $(PY) $$b; done

clean:
	rm -rf $(VENV) build *.egg-info out
