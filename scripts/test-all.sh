#!/usr/bin/env bash
# Runs every test of eaplan: the Rust workspace (unit, golden, invariant, proptest and CLI tests
# against the real binary), then the Python package: a virtual environment (.venv-test/, made
# if missing), the test requirements from the package index, the `eaplan` wheel built from py/
# and installed into it, and pytest (results against the CLI's JSON, error messages, stubtest,
# a 2-worker Dask LocalCluster), then the fleet report in headless Chromium
# (scripts/browser-test.py; skipped, saying so, where Chromium is not installed).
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
echo "== installing the test requirements into $venv"
"$py" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" "pytest>=7" "numpy>=1.23" "pandas>=1.5" "dask>=2023.1" \
    "distributed>=2023.1" "mypy>=1.8" "matplotlib>=3.6"
# A release build: the debug wheel runs the physics too slowly for the suite (> 10 min against
# ~15 s). It takes 3 min 21 s from cold on the developers' 2-core VM (2026-12-20, other builds beside it): pip's verbose log goes to a file, and a heartbeat
# every 15 s says how long it has run and what cargo is compiling.
echo "== building the eaplan wheel from py/ (release build: about 3 min from cold on 2 cores, seconds when warm) and installing it"
log="$(mktemp "${TMPDIR:-/tmp}/eaplan-wheel.XXXXXX.log")"
"$py" -m pip install --verbose --disable-pip-version-check --no-build-isolation \
    --force-reinstall --no-deps ./py >"$log" 2>&1 &
pip_pid=$!
trap 'kill "$pip_pid" 2>/dev/null || true' EXIT
wheel_start=$SECONDS
next_beat=15
while kill -0 "$pip_pid" 2>/dev/null; do
    sleep 1
    elapsed=$((SECONDS - wheel_start))
    if [ "$elapsed" -ge "$next_beat" ] && kill -0 "$pip_pid" 2>/dev/null; then
        next_beat=$((elapsed + 15))
        last="$(grep -E 'Compiling|Finished|Built wheel|Installing' "$log" | tail -n 1 | sed 's/^ *//' || true)"
        echo "   ... ${elapsed} s${last:+: $last}"
    fi
done
if ! wait "$pip_pid"; then
    echo "error: building or installing the wheel failed; the end of pip's log ($log):" >&2
    tail -n 40 "$log" >&2
    exit 1
fi
trap - EXIT
echo "   wheel built and installed in $((SECONDS - wheel_start)) s (log: $log)"

# The CLI the Python results are compared with (built by `cargo test` above).
target_dir="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --locked --quiet -p eaplan-cli
export EAPLAN_BIN="$target_dir/debug/eaplan"

echo "== pytest in py/ (includes the README code blocks)"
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
echo "== the fleet report in a real browser (headless Chromium; skipped with a message without it)"
"$py" scripts/browser-test.py --eaplan "$EAPLAN_BIN"

echo "== all tests passed in $((SECONDS - start)) s"
