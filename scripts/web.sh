#!/usr/bin/env bash
# Builds the web app with Trunk and serves it on http://127.0.0.1:8080 (Ctrl-C to stop).
#
#   bash scripts/web.sh            # size-optimized release (profile web-release + wasm-opt)
#   bash scripts/web.sh smoke      # the quick profile CI uses (no LTO, no wasm-opt)
#   PORT=9000 bash scripts/web.sh
#
# Installs what is missing first (trunk, wasm-bindgen-cli at the Cargo.lock version,
# wasm-opt from npm's binaryen 132): everything comes from crates.io and npm.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/ci-tools.sh web
export PATH="$PWD/node_modules/.bin:$HOME/.cargo/bin:$PATH"
profile=${1:-release}
cargo fetch --quiet # Trunk runs cargo --offline
if [ "$profile" = release ]; then
  trunk build --release
else
  trunk build --cargo-profile "$profile"
fi
echo "built dist/ ($profile):"
for f in dist/*.wasm dist/*.js; do
  printf '  %-48s %8d KiB' "$(basename "$f")" $(( $(stat -c %s "$f") / 1024 ))
  if command -v gzip >/dev/null; then printf '  (gzip %d KiB)' $(( $(gzip -9c "$f" | wc -c) / 1024 )); fi
  echo
done
port=${PORT:-8080}
echo "serving on http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory dist
