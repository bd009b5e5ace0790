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
# only where stable-baselines3 is installed in the venv; to run them in a venv of their own (SB3
# pulls in PyTorch, about 5.6 GB):
#
#   GOMDP_PYTHON_VENV=target/python-venv-sb3 GOMDP_PYTHON_EXTRA=stable-baselines3 scripts/test-python.sh -m sb3
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
venv="$root/${GOMDP_PYTHON_VENV:-target/python-venv}"
python=${PYTHON:-python3}
extra=${GOMDP_PYTHON_EXTRA:-}

if [ ! -x "$venv/bin/python" ]; then
    echo "== creating $venv"
    "$python" -m venv "$venv"
fi
echo "== installing gymnasium, numpy, pytest, maturin ${extra}"
# shellcheck disable=SC2086 # $extra is a list of package names
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "gymnasium>=1.1" numpy pytest "maturin>=1.9,<2" $extra

echo "== building gomdp (maturin develop --release)"
(cd crates/python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" "$venv/bin/maturin" develop --release --quiet)

echo "== pytest"
cd crates/python
"$venv/bin/python" -m pytest -q "$@"
