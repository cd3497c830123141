#!/usr/bin/env bash
# Fetch, into .whl/, the wheels a GPU machine of the device tool lacks for scripts/gpu_check.sh: that
# machine has Python 3.12 with PyTorch (CUDA) and numpy/scipy/numba/pytest, no package index, and takes a
# carried folder of at most 64 MiB. Versions: this checkout's .venv (so its tests' expectations hold).
# Usage: bash scripts/gpu_wheels.sh  (then carry .whl; gpu_check.sh installs it)
set -euo pipefail
cd "$(dirname "$0")/.."
exclude="$(git rev-parse --git-path info/exclude)"  # .whl/ stays out of git (the device tool carries it)
grep -qxF '/.whl/' "$exclude" 2>/dev/null || echo '/.whl/' >> "$exclude"
py=.venv/bin/python
names="torchrl tensordict pyvers hoptorch orjson gymnasium farama-notifications mujoco mujoco-core mujoco-studio
mujoco-studio-wasm glfw pyopengl deap moocore cffi pycparser platformdirs hydra-core omegaconf
antlr4-python3-runtime importlib-metadata lazy-importer"
platforms=""
for p in manylinux_2_28_x86_64 manylinux_2_27_x86_64 manylinux_2_17_x86_64 manylinux2014_x86_64 manylinux1_x86_64 any; do
  platforms="$platforms --platform $p"
done
mkdir -p .whl
for name in $names; do
  version=$($py -c "import importlib.metadata as m; print(m.version('$name'))")
  # a pure-Python package published as an sdist only (antlr4-python3-runtime 4.9.3) is built into a wheel here
  $py -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp $platforms \
    -d .whl "$name==$version" 2>/dev/null || $py -m pip wheel -q --no-deps -w .whl "$name==$version"
done
du -sh .whl
