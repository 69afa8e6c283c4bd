#!/usr/bin/env bash
# Do two builds of relief render the quick regression suite bit-identically? For changes that
# must not change any image (refactors): renders every case of tests/regression/suite.json with
# each binary (the same normal-map cache folder for both: texture paths seed the stochastic MIP
# level choice) and compares every channel of every EXR exactly (idiff -fail 0).
#   bash scripts/same_renders.sh OLD/relief NEW/relief [SUITE]      exit 0: all identical
set -euo pipefail
cd "$(dirname "$0")/.."
old=$1 new=$2 suite=${3:-tests/regression/suite.json}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export XDG_CACHE_HOME=$work/cache
for which in old new; do
  bin=${!which}
  "$bin" regress "$suite" -o "$work/$which" -q --threads 2 > "$work/$which.log" 2>&1 || true
done
differ=0 count=0
for image in "$work"/old/renders/*.exr; do
  name=$(basename "$image")
  count=$((count + 1))
  if [ ! -f "$work/new/renders/$name" ]; then
    echo "$name: missing from the new build's renders"; differ=$((differ + 1)); continue
  fi
  if ! idiff -a -fail 0 -warn 0 "$image" "$work/new/renders/$name" > "$work/diff.txt" 2>&1; then
    echo "$name: differs"; grep -E "Mean error|Max error|pixels" "$work/diff.txt" | sed 's/^/  /'
    differ=$((differ + 1))
  fi
done
[ "$count" -gt 0 ] || { echo "no renders from $old (see its log)"; cat "$work/old.log"; exit 2; }
echo "same_renders: $((count - differ)) of $count renders bit-identical"
[ "$differ" -eq 0 ]
