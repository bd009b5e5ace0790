#!/usr/bin/env bash
# Builds the Python package `gomdp` (crates/python) into a virtualenv under target/ and runs its
# pytest suite. Needs only Python >= 3.11 with pip and venv, a Rust toolchain, and PyPI.
#
#   scripts/test-python.sh              # build (release) and run the tests
#   scripts/test-python.sh -k vector    # extra arguments go to pytest
#
# The venv (target/python-venv) is kept between runs. The tests that compare with the `gomdp`
# command line use $GOMDP_BIN or target/{release,debug}/gomdp and are skipped when neither exists
# (`cargo test --workspace` builds target/debug/gomdp first). The SB3 tests (marker `sb3`) run
# only where stable-baselines3 is installed in the venv: see docs/python.md.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
venv="$root/target/python-venv"
python=${PYTHON:-python3}

if [ ! -x "$venv/bin/python" ]; then
    echo "== creating $venv"
    "$python" -m venv "$venv"
fi
echo "== installing gymnasium, numpy, pytest, maturin"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "gymnasium>=1.1" numpy pytest "maturin>=1.9,<2"

echo "== building gomdp (maturin develop --release)"
(cd crates/python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" "$venv/bin/maturin" develop --release --quiet)

echo "== pytest"
cd crates/python
"$venv/bin/python" -m pytest -q "$@"
