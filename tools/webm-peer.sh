#!/usr/bin/env bash
# mien's fitted Telegram WebM against ffmpeg's libvpx-vp9 fitted the way
# converters do it (a binary search over crf, lower quality until the file
# fits), from the same lossless frames: bytes, mean PSNR against those
# frames (both decoded by ffmpeg, alpha kept), and time. Then mien again
# with ffmpeg's file size as its budget: the two at the same size.
# Dev-only. Needs ffmpeg (Debian: apt-get install ffmpeg), Pillow, numpy.
#   tools/webm-peer.sh [TIMELINE] [BUDGET]
set -euo pipefail
cd "$(dirname "$0")/.."
timeline="${1:-timelines/wink.toml}"
budget="${2:-256000}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cargo build --release --quiet
mien=target/release/mien
"$mien" render "$timeline" --preset telegram -o "$work/probe.webm" --check -q
fps=$(sed -n 's/^fps = \([0-9.]*\).*/\1/p' "$timeline" | head -1); fps=${fps:-25}
"$mien" render "$timeline" -o "$work/frames/" --size 512 -q
t0=$(date +%s.%N)
"$mien" render "$timeline" --preset telegram -o "$work/mien.webm" -q
t1=$(date +%s.%N)
# Converters' loop: binary search for the lowest crf whose file fits.
lo=0 hi=63 tries=0 best=""
while [ "$lo" -le "$hi" ]; do
  mid=$(( (lo + hi) / 2 )); tries=$((tries + 1))
  ffmpeg -v error -y -framerate "$fps" -i "$work/frames/frame_%04d.png" -c:v libvpx-vp9 \
    -pix_fmt yuva420p -crf "$mid" -b:v 0 -an "$work/try.webm"
  if [ "$(stat -c %s "$work/try.webm")" -le "$budget" ]; then
    best=$mid; cp "$work/try.webm" "$work/ffmpeg.webm"; hi=$((mid - 1))
  else
    lo=$((mid + 1))
  fi
done
t2=$(date +%s.%N)
same=$(stat -c %s "$work/ffmpeg.webm")
"$mien" render "$timeline" --preset telegram --budget "$same" -o "$work/mien-same.webm" -q
python3 - "$work" "$fps" "$best" "$tries" "$t0" "$t1" "$t2" <<'PY'
import sys, glob, subprocess, os
import numpy as np
from PIL import Image
work, fps, crf, tries, t0, t1, t2 = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4], *map(float, sys.argv[5:])
frames = [np.asarray(Image.open(p).convert("RGBA"), float) for p in sorted(glob.glob(f"{work}/frames/frame_*.png"))]
def shown(path):
    d = f"{path}.dec"; os.makedirs(d, exist_ok=True)
    subprocess.run(["ffmpeg", "-v", "error", "-c:v", "libvpx-vp9", "-i", path, "-fps_mode", "passthrough",
                    "-pix_fmt", "rgba", f"{d}/%05d.png"], check=True)
    pts = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v", "-show_entries", "packet=pts_time",
                          "-of", "csv=p=0", path], check=True, capture_output=True, text=True).stdout.split()
    starts = [round(float(p.strip(",")) * 1000) for p in pts]
    imgs = [np.asarray(Image.open(p).convert("RGBA"), float) for p in sorted(glob.glob(f"{d}/*.png"))]
    return list(zip(starts, imgs))
def psnr(path):
    dec, vals = shown(path), []
    for i, f in enumerate(frames):
        t = round(i * 1000 / fps)
        g = [img for s, img in dec if s <= t][-1]
        m = f[..., 3] >= 128
        mse = ((f[..., :3] - g[..., :3]) ** 2)[m].mean()
        vals.append(99.0 if mse == 0 else 10 * np.log10(255 ** 2 / mse))
    return float(np.mean(vals))
for name, path, secs, what in [("mien --preset telegram", f"{work}/mien.webm", t1 - t0, "render + fit"),
                               (f"ffmpeg libvpx-vp9, crf {crf} after {tries} tries", f"{work}/ffmpeg.webm", t2 - t1, "fitting loop only"),
                               ("mien, budget = ffmpeg's size", f"{work}/mien-same.webm", None, "")]:
    t = f", {secs:.2f} s ({what})" if secs is not None else ""
    print(f"{name}: {os.path.getsize(path)} bytes, mean PSNR {psnr(path):.3f} dB{t}")
PY
