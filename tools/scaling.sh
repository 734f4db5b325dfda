#!/usr/bin/env bash
# Time and peak memory (max RSS, GNU time) of `mien render` on the
# astronaut photo at 256², 512², 1024² and 2048², for 1 s, 10 s and 60 s
# clips at 25 fps (keys every half second, cycling through six expressions),
# to GIF and to APNG. 2048² stops at 10 s. Dev-only. Usage:
#   tools/scaling.sh [MIEN]
set -euo pipefail
cd "$(dirname "$0")/.."
mien="${1:-target/release/mien}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "| size | clip | frames | GIF wall | GIF peak | APNG wall | APNG peak |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for size in 256 512 1024 2048; do
  for secs in 1 10 60; do
    [ "$size" = 2048 ] && [ "$secs" = 60 ] && continue
    tl="$work/t.toml"
    tools/photo-clip.sh "$size" "$secs" > "$tl"
    row="| ${size}² | $secs s | $((secs * 25)) |"
    for ext in gif png; do
      /usr/bin/time -f "%e %M" -o "$work/time" "$mien" render "$tl" -o "$work/out.$ext" -q 2> /dev/null
      read -r wall kb < "$work/time"
      row="$row $wall s | $((kb / 1024)) MiB |"
    done
    echo "$row"
  done
done
