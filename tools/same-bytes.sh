#!/usr/bin/env bash
# Renders every example timeline (GIF, APNG, PNG frames), the benchmark clip,
# the contact sheet, the inspection overlay and a still of every profile with
# this working tree's build and with REV's, and compares the bytes. A refactor
# must leave them identical. Dev-only.
#   tools/same-bytes.sh [REV]      (default: HEAD)
set -euo pipefail
cd "$(dirname "$0")/.."
rev="${1:-HEAD}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
old="$(tools/build-rev.sh "$rev" "$work")"
echo "building the working tree (release)…"
cargo build --release --quiet
render() { # BIN OUTDIR
  local bin="$1" out="$2"
  mkdir -p "$out"
  for t in timelines/*.toml benches/clip.toml; do
    local n; n="$(basename "$t" .toml)"
    "$bin" render "$t" -o "$out/$n.gif" -q
    "$bin" render "$t" -o "$out/$n.png" -q
    "$bin" render "$t" -o "$out/$n-frames/" -q
  done
  "$bin" sheet --face faces/sample.png --landmarks faces/sample.json -o "$out/sheet.png" > /dev/null
  "$bin" inspect --face faces/sample.png --landmarks faces/sample.json -o "$out/inspect.png" > /dev/null
  for p in $("$bin" profiles | awk '/^Expressions:/{e=1;next} /^Visemes:/{e=0} e{print $1}'); do
    "$bin" still --face faces/sample.png --landmarks faces/sample.json --profile "$p" -o "$out/still-$p.png" > /dev/null
  done
}
render "$old" "$work/old"
render target/release/mien "$work/new"
n=$(find "$work/old" -type f | wc -l)
if diff -rq "$work/old" "$work/new"; then
  echo "identical: all $n files ($rev vs the working tree)"
else
  echo "DIFFERENT (above), of $n files"
  exit 1
fi
