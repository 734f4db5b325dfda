#!/usr/bin/env bash
# Contact sheets of every profile on the sample, two photos and a cartoon in
# another style, rendered by two mien binaries (before and after a change),
# into docs/sheets/ (small PNGs: 128 px tiles, quantised to 256 colours with
# Pillow). Usage:
#   tools/contact-sheets.sh BEFORE_BIN AFTER_BIN
# The cartoon's files come from `cargo run --example cartoons` (built with
# the release profile, or PROFILE=dev for a quicker build). A face's
# fourth field names its rigid regions (docs/points.md), given to a binary
# that knows --rigid.
set -euo pipefail
cd "$(dirname "$0")/.."
before=$1 after=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cargo run --quiet --profile "${PROFILE:-release}" --example cartoons -- "$tmp/cartoons" > /dev/null
mkdir -p docs/sheets
faces=(
  "sample faces/sample.png faces/sample.json"
  "astronaut tests/photos/astronaut.jpg tests/photos/astronaut.pts"
  "grace_hopper tests/photos/grace_hopper.jpg tests/photos/grace_hopper.pts tests/photos/grace_hopper-glasses.json"
  "flat $tmp/cartoons/flat.png $tmp/cartoons/flat.json"
  "line-art $tmp/cartoons/line-art.png $tmp/cartoons/line-art.json"
)
for f in "${faces[@]}"; do
  read -r name face points rigid <<< "$f"
  for which in before after; do
    bin=$before; [ "$which" = after ] && bin=$after
    extra=()
    if [ -n "${rigid:-}" ] && "$bin" sheet --help | grep -q -- --rigid; then extra=(--rigid "$rigid"); fi
    "$bin" sheet --face "$face" --landmarks "$points" "${extra[@]}" --tile 128 -o "$tmp/sheet.png" 2> /dev/null
    python3 -c "import sys; from PIL import Image; Image.open(sys.argv[1]).convert('RGB').quantize(256, dither=Image.Dither.NONE).save(sys.argv[2], optimize=True)" "$tmp/sheet.png" "docs/sheets/$name-$which.png"
  done
done
ls -l docs/sheets
