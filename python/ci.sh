#!/usr/bin/env bash
# The Python package's tests, as CI runs them after `cargo test`: a fresh
# virtual environment, maturin, NumPy and pytest from the package registry,
# the extension built by `maturin develop` in the dev profile (so that it
# reuses the dependencies `cargo test` compiled into target/debug: only
# pyo3, numpy, the GUI-free library and the extension are compiled), then
# pytest. Users install with `pip install ./python`, a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/ci-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "maturin>=1.9,<2" numpy pytest
(
    cd python
    VIRTUAL_ENV="$PWD/../$venv" PATH="$PWD/../$venv/bin:$PATH" maturin develop --quiet
)
"$venv/bin/python" -m pytest python/tests -q
