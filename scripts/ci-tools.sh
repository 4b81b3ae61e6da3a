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

# Trunk 0.22.1 declares rustc 1.96 but builds on 1.95; without LTO it installs in minutes.
TRUNK_VERSION=0.22.1
ensure_trunk() {
  if [ "$(trunk --version 2>/dev/null | awk '{print $2}')" != "$TRUNK_VERSION" ]; then
    echo "installing trunk $TRUNK_VERSION"
    fast_install trunk --version "$TRUNK_VERSION" --locked --ignore-rust-version
  fi
}

# wasm-opt from npm's binaryen 132 (Debian's 108 breaks wasm-bindgen output), playwright-core
# and pngjs for the browser smoke test: all pinned in package.json.
ensure_node_tools() {
  if [ ! -x "$root/node_modules/.bin/wasm-opt" ] || [ ! -d "$root/node_modules/playwright-core" ] || [ ! -d "$root/node_modules/pngjs" ]; then
    (cd "$root" && npm install --no-audit --no-fund)
  fi
}

# Debian's Chromium, driven by playwright-core (its own browser download is not reachable).
ensure_chromium() {
  if ! command -v chromium >/dev/null; then
    echo "installing chromium"
    (apt-get install -y chromium >/dev/null 2>&1 || (apt-get update >/dev/null && apt-get install -y chromium >/dev/null))
  fi
}

case "${1:-all}" in
  wasm) ensure_wasm_target; ensure_wasm_bindgen ;;
  web) ensure_wasm_target; ensure_wasm_bindgen; ensure_trunk; ensure_node_tools ;;
  browser) ensure_chromium; ensure_node_tools ;;
  all) ensure_wasm_target; ensure_wasm_bindgen; ensure_trunk; ensure_node_tools; ensure_chromium ;;
  *) echo "unknown tool set: $1" >&2; exit 2 ;;
esac
