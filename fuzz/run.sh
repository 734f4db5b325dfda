#!/usr/bin/env bash
# Runs every fuzz target for a bounded time (default 60 s each), seeded with
# the project's own example and fixture files. Not run in CI.
#   fuzz/run.sh [SECONDS]
# Needs cargo-fuzz (`cargo install cargo-fuzz`). cargo-fuzz wants nightly
# flags; on a stable toolchain RUSTC_BOOTSTRAP=1 lets them through.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
mkdir -p corpus/timeline corpus/landmarks corpus/lipsync corpus/files
cp ../timelines/*.toml ../tests/bad/*.toml corpus/timeline/
cp ../faces/sample.json corpus/landmarks/
cp ../tests/data/lipsync/* ../timelines/lipsync/* corpus/lipsync/
cp ../timelines/hello.toml ../faces/sample.json ../tests/bad/1hz.wav ../tests/data/lipsync/* corpus/files/
for target in timeline landmarks lipsync files; do
  echo "== $target: ${secs} s"
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$target" "corpus/$target" -- -max_total_time="$secs" -max_len=4096 2>&1 | tail -n 3
done
