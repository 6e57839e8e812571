#!/usr/bin/env bash
# Update the vendored uPlot (the studio page's charts) from the npm registry:
#   bash scripts/vendor-uplot.sh [VERSION]      (default: the pinned version below)
# Copies package/dist/uPlot.iife.min.js, package/dist/uPlot.min.css and package/LICENSE
# into static/vendor/uplot/ and records the version there. Needs npm and network.
set -euo pipefail
VERSION="${1:-1.6.32}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
DEST="$ROOT/static/vendor/uplot"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
(cd "$TMP" && npm pack --silent "uplot@$VERSION" >/dev/null && tar xzf uplot-"$VERSION".tgz)
mkdir -p "$DEST"
cp "$TMP/package/dist/uPlot.iife.min.js" "$TMP/package/dist/uPlot.min.css" "$TMP/package/LICENSE" "$DEST/"
echo "uplot $VERSION (npm package uplot, MIT): uPlot.iife.min.js, uPlot.min.css, LICENSE" > "$DEST/VERSION"
echo "static/vendor/uplot now holds uplot $VERSION"
