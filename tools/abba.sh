#!/usr/bin/env bash
# Times `mien render` of the benchmark photo clip (tools/photo-clip.sh) with
# REV's build and the working tree's, alternated REV, tree, tree, REV for
# ROUNDS rounds: this machine's speed swings between minutes, so the two
# are compared only in the same ones. Prints each run (wall s, user s,
# system s, peak KiB, and the machine's steal time: seconds its virtual
# CPUs waited for the host, from /proc/stat), then per build the mean wall
# time, its range, the mean CPU time, the runs over LIMIT seconds, the
# peak memory and the steal time, and whether the two outputs are the same
# bytes. Dev-only.
#   tools/abba.sh REV [ROUNDS=8] [SIZE=512] [SECS=60] [EXT=gif] [LIMIT=3]
set -euo pipefail
cd "$(dirname "$0")/.."
rev="$1" rounds="${2:-8}" size="${3:-512}" secs="${4:-60}" ext="${5:-gif}" limit="${6:-3}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# Copies, so that a build during the runs changes neither.
old="$(tools/build-rev.sh "$rev" "$work")"
echo "building the working tree (release)…" >&2
cargo build --release --quiet
cp target/release/mien "$work/new"
tools/photo-clip.sh "$size" "$secs" > "$work/clip.toml"
tick="$(getconf CLK_TCK)"
steal() { awk '/^cpu /{print $9}' /proc/stat 2> /dev/null || echo 0; }
run() { # NAME BINARY
  local before
  before="$(steal)"
  /usr/bin/time -f "%e %U %S %M" -o "$work/time" "$2" render "$work/clip.toml" -o "$work/out-$1.$ext" -q 2> /dev/null
  echo "$1 $(cat "$work/time") $(awk -v a="$before" -v b="$(steal)" -v t="$tick" 'BEGIN { printf "%.2f", (b - a) / t }')"
}
for ((i = 0; i < rounds; i++)); do
  run "$rev" "$old"
  run tree "$work/new"
  run tree "$work/new"
  run "$rev" "$old"
done | tee "$work/runs"
awk -v limit="$limit" '
  { n[$1]++; wall[$1] += $2; cpu[$1] += $3 + $4
    if (!($1 in lo) || $2 < lo[$1]) lo[$1] = $2
    if ($2 > hi[$1]) hi[$1] = $2
    if ($2 > limit) over[$1]++
    if ($5 > peak[$1]) peak[$1] = $5
    steal[$1] += $6 }
  END { for (k in n) printf "%s: %d runs, wall %.3f s (%.2f–%.2f), CPU %.2f s, %d over %s s, peak %d KiB, steal %.2f s\n",
        k, n[k], wall[k] / n[k], lo[k], hi[k], cpu[k] / n[k], over[k], limit, peak[k], steal[k] }' "$work/runs"
if cmp -s "$work/out-$rev.$ext" "$work/out-tree.$ext"; then echo "outputs: the same bytes"; else echo "outputs: different bytes"; fi
