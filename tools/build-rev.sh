#!/usr/bin/env bash
# Builds REV's release binary in a temporary worktree under WORK (a folder
# the caller removes), copies it to WORK/mien-REV (characters of REV other
# than letters, digits, '.', '_' and '-' made '_'), removes the worktree
# and prints the copy's path. Used by same-bytes.sh and abba.sh. Dev-only.
#   tools/build-rev.sh REV WORK
set -euo pipefail
cd "$(dirname "$0")/.."
rev="$1" work="$2"
tag="$(printf %s "$rev" | tr -c 'A-Za-z0-9._-' _)"
tree="$work/tree-$tag"
trap 'git worktree remove --force "$tree" > /dev/null 2>&1 || true' EXIT
git worktree add --detach -q "$tree" "$rev"
echo "building $rev (release)…" >&2
(cd "$tree" && CARGO_TARGET_DIR="$work/target-$tag" cargo build --release --quiet)
cp "$work/target-$tag/release/mien" "$work/mien-$tag"
echo "$work/mien-$tag"
