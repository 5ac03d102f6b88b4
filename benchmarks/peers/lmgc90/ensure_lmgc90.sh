#!/usr/bin/env bash
# Print the prefix of an LMGC90 3.0.0 build with a working pylmgc90, building it first when needed.
#
#   benchmarks/peers/lmgc90/ensure_lmgc90.sh        # -> $HOME/.cache/bcm-peers/lmgc90-<sha12>
#   "$(ensure_lmgc90.sh)/venv/bin/python" -c "from pylmgc90 import chipy"
#
# The cache directory is keyed on the first 12 hex digits of the sha256 of the source archive, so a
# different archive gets a fresh build and an unchanged one is built once. The build is
# build.sh beside the archive (LMGC90_PEER_DIR, default ../shared/peers/lmgc90 from the repository
# root, else /work/shared/peers/lmgc90); it takes about 5 min on 2 cores and runs under nice.
# Concurrent callers wait on a lock in the cache root; a broken or partial build is removed and
# redone. Progress goes to stderr; stdout carries only the prefix.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
PEER=${LMGC90_PEER_DIR:-}
if [ -z "$PEER" ]; then
  for d in "$ROOT/../shared/peers/lmgc90" /work/shared/peers/lmgc90; do
    [ -f "$d/lmgc90-src.tar.xz" ] && PEER=$(cd "$d" && pwd) && break
  done
fi
[ -n "$PEER" ] && [ -f "$PEER/lmgc90-src.tar.xz" ] && [ -f "$PEER/build.sh" ] || {
  echo "ensure_lmgc90: no lmgc90-src.tar.xz + build.sh found (set LMGC90_PEER_DIR)" >&2; exit 2; }
KEY=$(sha256sum "$PEER/lmgc90-src.tar.xz" | cut -c1-12)
CACHE=${BCM_PEERS_CACHE:-$HOME/.cache/bcm-peers}
PREFIX="$CACHE/lmgc90-$KEY"
works() { [ -f "$PREFIX/.built" ] && "$PREFIX/venv/bin/python" -c "from pylmgc90 import pre, chipy" >/dev/null 2>&1; }
mkdir -p "$CACHE"
exec 9>"$CACHE/.lmgc90-$KEY.lock"
flock 9
if ! works; then
  echo "ensure_lmgc90: building LMGC90 into $PREFIX (about 5 min)" >&2
  rm -rf "$PREFIX"
  t0=$(date +%s)
  nice -n 10 bash "$PEER/build.sh" "$PREFIX" >&2
  echo "$KEY $(date -u +%FT%TZ) $(( $(date +%s) - t0 ))s" > "$PREFIX/.built"
  works || { echo "ensure_lmgc90: build finished but pylmgc90 does not import" >&2; exit 1; }
  echo "ensure_lmgc90: built in $(( $(date +%s) - t0 )) s" >&2
fi
echo "$PREFIX"
