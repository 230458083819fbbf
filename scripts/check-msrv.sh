#!/usr/bin/env bash
# The declared rust-version must be the one the code needs. let-chains (`if let … && …`) are
# stable from Rust 1.88, so a workspace that uses them must declare at least 1.88; clippy's
# `incompatible_msrv` lint (on by default, run with -D warnings in .ci/run) checks every std API
# against the same number. When a 1.88 toolchain is installed, the workspace is also built with
# it; without one (this machine cannot download toolchains) that step says so and is skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
declared=$(sed -n 's/^rust-version = "\([0-9.]*\)"/\1/p' Cargo.toml | head -1)
if [ -z "$declared" ]; then
    echo "error: no rust-version in [workspace.package]" >&2
    exit 1
fi
at_least() { [ "$(printf '%s\n%s\n' "$2" "$1" | sort -V | head -1)" = "$2" ]; }
if grep -rEq --include='*.rs' '&&[[:space:]]*let[[:space:]]' crates cli py tests benches examples 2>/dev/null; then
    if ! at_least "$declared" "1.88"; then
        echo "error: the code uses let-chains (Rust >= 1.88) but rust-version = $declared" >&2
        exit 1
    fi
    echo "rust-version = $declared: the let-chains in the code need 1.88, satisfied"
else
    echo "rust-version = $declared (no let-chains found)"
fi
if command -v rustup >/dev/null 2>&1 && rustup toolchain list 2>/dev/null | grep -q "^1\.88"; then
    cargo +1.88 check --workspace --locked --quiet
    echo "cargo +1.88 check: ok"
else
    echo "note: no 1.88 toolchain installed; the MSRV build was skipped (clippy's incompatible_msrv checked std APIs)"
fi
