# gta2 — fresh machine to running system in two commands: `make demo`, `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
APT_PACKAGES := libgl1 libegl1 libgl1-mesa-dri libosmesa6 libusb-1.0-0 libgomp1 postgresql
export MUJOCO_GL ?= egl

.PHONY: setup system-packages demo test test-fast bench lint clean

# Debian packages for offscreen GL (MuJoCo), open3d (libusb, libEGL/libGL), pinocchio (libgomp)
# and the PostgreSQL server the store's tests start (the store's PostgreSQL backend)
system-packages:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

$(BIN)/gta2: pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	@touch $@

setup: system-packages $(BIN)/gta2

demo: setup
	$(BIN)/python deploy/demo.py

test: setup
	$(BIN)/python -m pytest

test-fast: setup
	$(BIN)/python -m pytest -m "not slow"

# the 14-task suite through the real services (about 35 min on 2 cores); report in data/bench/
bench: setup
	$(BIN)/gta2 bench --tasks all --seeds 1000-1019 --parallel 2 --refine 3 --reuse

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	$(BIN)/gta2 down || true
	rm -rf data
