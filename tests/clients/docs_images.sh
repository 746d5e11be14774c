#!/usr/bin/env bash
# Makes the figures of docs/export.md, "Checked in Blender and three.js":
# renders every corpus scene with rayshade and with Blender Cycles from the
# exported .glb (tests/clients/blender_compare.py), writes the side-by-side
# images (rayshade | Blender with --lights-for viewers, Unitless import |
# Blender with --lights-for blender, Standard import) to docs/images/ and
# prints the Markdown table of luminance ratios and correlations. Needs the
# venv that .ci/run makes (tests/tmp/venv, with bpy) and ../shared/corpus.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
out=tests/tmp/blender-docs
mkdir -p "$out" docs/images
tests/tmp/venv/bin/python tests/clients/blender_compare.py \
    --rayshade target/release/rayshade --out "$out" \
    --images docs/images --markdown "$out/table.md" "$@" || true
cat "$out/table.md"
