#!/usr/bin/env bash
# Writes to standard output the timeline of the benchmark photo clip: the
# astronaut at SIZE² for SECS seconds at 25 fps, keys every half second
# cycling through six expressions. Used by scaling.sh and abba.sh. Dev-only.
#   tools/photo-clip.sh SIZE SECS
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
size="$1" secs="$2"
echo "face = \"$root/tests/photos/astronaut.jpg\""
echo "landmarks = \"$root/tests/photos/astronaut.pts\""
echo "fps = 25"
echo "duration = $secs.0"
echo "size = $size"
echo "loop = false"
exprs=(neutral laugh surprise kiss angry smile)
for ((k = 0; k < 2 * secs; k++)); do
  echo "[[keys]]"
  echo "at = $((k / 2)).$((k % 2 * 5))"
  echo "expression = \"${exprs[k % 6]}\""
done
