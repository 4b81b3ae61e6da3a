#!/usr/bin/env bash
# Installs the tools CI needs, skipping each one whose right version is already present.
# Sourced by .ci/run; also usable by hand:  bash scripts/ci-tools.sh [wasm|web|browser|all]
#
# Versions come from the repository (Cargo.lock for wasm-bindgen, Trunk.toml for trunk), so
# the tools cannot drift from the build. Tools are installed without LTO: CI has 2 cores.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export PATH="$HOME/.cargo/bin:$root/node_modules/.bin:$PATH"

# Release profile for `cargo install`: no LTO, many codegen units (minutes instead of tens).
fast_install() {
  CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 \
    CARGO_PROFILE_RELEASE_OPT_LEVEL=2 cargo install "$@"
}

lock_version() { # lock_version CRATE -> version recorded in Cargo.lock
  awk -v n="$1" '$0 == "name = \"" n "\"" { getline; gsub(/version = |"/, ""); print; exit }' "$root/Cargo.lock"
}

ensure_wasm_target() {
  rustup target list --installed | grep -qx wasm32-unknown-unknown ||
    rustup target add wasm32-unknown-unknown
}

ensure_wasm_bindgen() {
  local want; want=$(lock_version wasm-bindgen)
  if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$want" ]; then
    echo "installing wasm-bindgen-cli $want (matches Cargo.lock)"
    fast_install wasm-bindgen-cli --version "$want"
  fi
}

case "${1:-all}" in
  wasm) ensure_wasm_target; ensure_wasm_bindgen ;;
  all) ensure_wasm_target; ensure_wasm_bindgen ;;
  *) echo "unknown tool set: $1" >&2; exit 2 ;;
esac
