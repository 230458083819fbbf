#!/usr/bin/env bash
# Runs every test of eaplan: the Rust workspace (unit, golden, invariant, proptest and CLI tests
# against the real binary).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust workspace tests"
if cargo nextest --version >/dev/null 2>&1; then
  cargo nextest run --workspace --locked
else
  cargo test --workspace --locked
fi
