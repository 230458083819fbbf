#!/usr/bin/env bash
# Runs every test of eaplan: the Rust workspace (unit, golden, invariant, proptest and CLI tests
# against the real binary), then the Python package: a virtual environment (.venv-test/, made
# if missing), the test requirements from the package index, the `eaplan` wheel built from py/
# and installed into it, and pytest (results against the CLI's JSON, error messages, stubtest,
# a 2-worker Dask LocalCluster).
#
# Environment: PYTHON (default python3, >= 3.10) makes the venv; EAPLAN_VENV moves it.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS

echo "== Rust workspace tests"
# The default members: every crate but py/, the extension module, which is tested from Python
# below (its test harness would have to link libpython). nextest when present: a summary line
# that counts every test.
if cargo nextest --version >/dev/null 2>&1; then
    cargo nextest run --locked
else
    cargo test --locked
fi

echo "== Python package (py/)"
venv="${EAPLAN_VENV:-.venv-test}"
if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
py="$(cd "$venv" && pwd)/bin/python"
"$py" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" "pytest>=7" "numpy>=1.23" "pandas>=1.5" "dask>=2023.1" \
    "distributed>=2023.1" "mypy>=1.8" "matplotlib>=3.6"
# A release build: the debug wheel runs the physics too slowly for the suite (> 10 min against
# ~15 s).
"$py" -m pip install --quiet --disable-pip-version-check --no-build-isolation \
    --force-reinstall --no-deps ./py

# The CLI the Python results are compared with (built by `cargo test` above).
target_dir="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --locked --quiet -p eaplan-cli
export EAPLAN_BIN="$target_dir/debug/eaplan"

set +e
(cd py && "$py" -m pytest -p no:cacheprovider -q)
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "error: pytest collected no Python tests" >&2
    exit 1
fi
if [ "$rc" -ne 0 ]; then
    exit "$rc"
fi
echo "== all tests passed in $((SECONDS - start)) s"
