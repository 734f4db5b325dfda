#!/usr/bin/env bash
# mien's fitted WhatsApp WebP against ffmpeg's libwebp_anim fitted the way
# converters do it (lower the quality until the file fits), from the same
# lossless frames: bytes, mean PSNR against those frames, and time. Then
# mien again with ffmpeg's file size as its budget: the two at the same size.
# Dev-only. Needs ffmpeg (Debian: apt-get install ffmpeg), Pillow and numpy.
#   tools/webp-peer.sh [TIMELINE] [BUDGET]
set -euo pipefail
cd "$(dirname "$0")/.."
timeline="${1:-timelines/hello.toml}"
budget="${2:-500000}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cargo build --release --quiet
mien=target/release/mien
fps=$(sed -n 's/^fps = \([0-9.]*\).*/\1/p' "$timeline" | head -1); fps=${fps:-25}
"$mien" render "$timeline" -o "$work/frames/" --size 512 -q
t0=$(date +%s.%N)
"$mien" render "$timeline" --preset whatsapp -o "$work/mien.webp" -q
t1=$(date +%s.%N)
tries=0
for q in 100 95 90 85 80 75 70 65 60 55 50 45 40 35 30 25 20 15 10 5 0; do
  tries=$((tries + 1))
  ffmpeg -v error -y -framerate "$fps" -i "$work/frames/frame_%04d.png" -c:v libwebp_anim \
    -lossless 0 -q:v "$q" -loop 0 "$work/ffmpeg.webp"
  if [ "$(stat -c %s "$work/ffmpeg.webp")" -le "$budget" ]; then break; fi
done
t2=$(date +%s.%N)
same=$(stat -c %s "$work/ffmpeg.webp")
"$mien" render "$timeline" --preset whatsapp --budget "$same" -o "$work/mien-same.webp" -q
python3 - "$work" "$fps" "$q" "$tries" "$t0" "$t1" "$t2" <<'PY'
import sys, glob
import numpy as np
from PIL import Image
work, fps, q, tries, t0, t1, t2 = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4], *map(float, sys.argv[5:])
frames = [np.asarray(Image.open(p).convert("RGBA"), float) for p in sorted(glob.glob(f"{work}/frames/frame_*.png"))]
def durations(path):
    b = open(path, "rb").read()
    at, out = 12, []
    while at + 8 <= len(b):
        n = int.from_bytes(b[at + 4:at + 8], "little")
        if b[at:at + 4] == b"ANMF":
            out.append(int.from_bytes(b[at + 8 + 12:at + 8 + 15], "little"))
        at += 8 + n + n % 2
    return out
def shown(path):
    im = Image.open(path)
    out, t = [], 0.0
    for k, d in enumerate(durations(path)):
        im.seek(k)
        out.append((t, t + d, np.asarray(im.convert("RGBA"), float)))
        t += d
    return out
def psnr(path):
    dec, vals = shown(path), []
    for i, f in enumerate(frames):
        t = round(i * 1000 / fps)
        g = next(d for s, e, d in dec if s <= t < e or e == dec[-1][1])
        m = f[..., 3] >= 128
        mse = ((f[..., :3] - g[..., :3]) ** 2)[m].mean()
        vals.append(99.0 if mse == 0 else 10 * np.log10(255 ** 2 / mse))
    return float(np.mean(vals))
import os
for name, path, secs, what in [("mien --preset whatsapp", f"{work}/mien.webp", t1 - t0, "render + fit"),
                               (f"ffmpeg libwebp_anim, q {q} after {tries} tries", f"{work}/ffmpeg.webp", t2 - t1, "fitting loop only"),
                               ("mien, budget = ffmpeg's size", f"{work}/mien-same.webp", None, "")]:
    t = f", {secs:.2f} s ({what})" if secs is not None else ""
    print(f"{name}: {os.path.getsize(path)} bytes, mean PSNR {psnr(path):.3f} dB{t}")
PY
