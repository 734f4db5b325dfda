#!/usr/bin/env bash
# Peak memory (max RSS, GNU time) of mien on the worst inputs its default
# limits allow: a 48-megapixel photo (8000 × 6000, noisy so nothing
# compresses), a 2048² clip, a timeline and a lip-sync file just under the
# 8 MiB text bound, and a 100 000-key timeline. Dev-only; needs python3 with
# Pillow and numpy, and /usr/bin/time. Usage: tools/peak-memory.sh [MIEN]
set -euo pipefail
cd "$(dirname "$0")/.."
mien="${1:-target/release/mien}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 - "$work" <<'PY'
import json, sys
import numpy as np
from PIL import Image
work = sys.argv[1]
fdp = json.load(open("faces/sample.json"))
face = Image.open("faces/sample.png").convert("RGB")
W, H, k = 8000, 6000, 10.0
big = Image.fromarray(np.random.default_rng(1).integers(0, 256, (H, W, 3), dtype=np.uint8))
big.paste(face.resize((5120, 5120)), (1440, 440))
big.save(f"{work}/big.png", compress_level=1)
big.save(f"{work}/big.jpg", quality=95)
for p in fdp["points"]:
    p["x"] = p["x"] * k + 1440
    p["y"] = p["y"] * k + 440
fdp["image"] = {"width": W, "height": H}
json.dump(fdp, open(f"{work}/big.json", "w"))
head = 'face = "big.png"\nlandmarks = "big.json"\n'
# 2048² GIF, 2 s.
open(f"{work}/size.toml", "w").write(head + 'size = 2048\nduration = 2\n[[keys]]\nat = 0\nexpression = "laugh"\n[[keys]]\nat = 2\nexpression = "surprise"\n')
# A timeline just under the text bound, with most keys the event bound allows.
keys = "".join(f'[[keys]]\nat = {i * 0.001:.3f}\nexpression = "smile"\nset.open_jaw = 0.5\n' for i in range(100000))
open(f"{work}/keys.toml", "w").write(head + 'size = 64\nduration = 1\n' + keys)
# A timeline of keys just under the text bound (more keys than the event
# bound: refused after it is parsed).
key = '[[keys]]\nat = 0.5\nexpression = "smile"\nset.open_jaw = 0.5\n'
open(f"{work}/huge.toml", "w").write(head + key * ((8 << 20) // len(key) - 10))
# A lip-sync script just under 8 MiB (more cues than the event bound:
# refused after it is read).
cue = "12.3456 ah\n"
open(f"{work}/cues.txt", "w").write(cue * ((8 << 20) // len(cue) - 10))
open(f"{work}/cues.toml", "w").write(head + 'size = 64\n[lipsync]\nfile = "cues.txt"\n')
PY
ls -l "$work"
peak() {
  local label="$1"; shift
  /usr/bin/time -f "%M" -o "$work/rss" "$mien" "$@" > /dev/null 2> "$work/err" || true
  printf '%-44s %6d MiB  (%s)\n' "$label" "$(( $(tail -n 1 "$work/rss") / 1024 ))" "$(head -c 90 "$work/err" | tr '\n' ' ')"
}
peak "still, 48 MP PNG"            still --face "$work/big.png" --landmarks "$work/big.json" --profile laugh -o "$work/o.png"
peak "still, 48 MP JPEG"           still --face "$work/big.jpg" --landmarks "$work/big.json" --profile laugh -o "$work/o.jpg"
peak "sheet, 48 MP PNG"            sheet --face "$work/big.png" --landmarks "$work/big.json" -o "$work/s.png"
peak "inspect, 48 MP PNG"          inspect --face "$work/big.png" --landmarks "$work/big.json" -o "$work/i.png"
peak "render 2048² GIF 2 s from 48 MP" render "$work/size.toml" -o "$work/o.gif" -q
peak "render 2048² APNG 2 s from 48 MP" render "$work/size.toml" -o "$work/o.apng.png" -q
peak "render 100 000 keys"         render "$work/keys.toml" -o "$work/k.gif" -q
peak "render, 8 MiB of keys"      render "$work/huge.toml" -o "$work/h.gif" -q
peak "render, 8 MiB lip-sync file" render "$work/cues.toml" -o "$work/c.gif" -q
