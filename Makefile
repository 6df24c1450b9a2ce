# The README's two commands: `make demo` and `make test`.
# Each creates .venv/ if it is missing, installs the package into it (editable) with
# everything it needs, then runs; neither needs root. DDS discovery stays on this
# machine (loopback). Chromium, for test/test_view.py only, is installed by .ci/run.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
PYTEST_ARGS ?=

export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: test demo bench clean-venv

INTERFACE_SOURCES := $(wildcard $(addprefix interfaces/*/,CMakeLists.txt package.xml msg/*.msg srv/*.srv action/*.action))

$(STAMP): setup.py setup.cfg package.xml tools/build_interfaces.sh $(INTERFACE_SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,colcon]'
	# compile the Numba kernels once into their cache (about 30 s), not in a test or a node
	$(PY) -m baxter_constrained_ctrl.precompile
	bash tools/build_interfaces.sh $(VENV)
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

demo: $(STAMP)
	$(VENV)/bin/baxter_ctrl demo

bench: $(STAMP)
	$(VENV)/bin/baxter_ctrl bench

clean-venv:
	rm -rf $(VENV)
