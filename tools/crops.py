#!/usr/bin/env python3
"""Enlarged crops of the mouth (or the eyes) of every test face, posed by a
mien binary, beside the input: one row a face, one column a pose, 3× (dev-only;
Pillow). The cartoons come from `cargo run --example cartoons -- DIR`.

    python3 tools/crops.py BIN CARTOONS_DIR OUT.png input,mm,smile,eh,ah [mouth|eyes]
"""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image, ImageDraw

root = Path(__file__).resolve().parent.parent
binary, cartoons, out, poses = sys.argv[1], Path(sys.argv[2]), sys.argv[3], sys.argv[4].split(",")
region = sys.argv[5] if len(sys.argv) > 5 else "mouth"
faces = [
    ("sample", root / "faces/sample.png", root / "faces/sample.json", None),
    ("astronaut", root / "tests/photos/astronaut.jpg", root / "tests/photos/astronaut.pts", None),
    ("grace_hopper", root / "tests/photos/grace_hopper.jpg", root / "tests/photos/grace_hopper.pts",
     root / "tests/photos/grace_hopper-glasses.json"),
    ("line-art", cartoons / "line-art.png", cartoons / "line-art.json", None),
    ("flat", cartoons / "flat.png", cartoons / "flat.json", None),
]


def box(points):
    """The region's box in picture pixels (mien's 66 ids or iBUG's 68)."""
    if points.suffix == ".json":
        p = {q["id"]: (q["x"], q["y"]) for q in json.loads(points.read_text())["points"]}
        ids = range(51, 67) if region == "mouth" else range(17, 39)
    else:
        text = points.read_text()
        body = text.split("{")[1].split("}")[0].split("\n")
        p = dict(enumerate([tuple(map(float, l.split())) for l in body if l.strip()]))
        ids = range(48, 68) if region == "mouth" else range(17, 48)
    xs, ys = [p[i][0] for i in ids], [p[i][1] for i in ids]
    m = 0.35 * (max(xs) - min(xs))
    up, down = (1.2, 1.3) if region == "mouth" else (0.8, 1.3)
    return int(min(xs) - m), int(min(ys) - m * up), int(max(xs) + m), int(max(ys) + m * down)


rows = []
with tempfile.TemporaryDirectory() as tmp:
    for name, face, points, rigid in faces:
        b = box(points)
        tiles = []
        for pose in poses:
            if pose == "input":
                im = Image.open(face).convert("RGB")
            else:
                o = Path(tmp) / f"{name}-{pose}.png"
                args = [binary, "still", "--face", str(face), "--landmarks", str(points), "-o", str(o)]
                args += ["--viseme", pose] if pose in ("mm", "eh", "ah", "oh") else ["--profile", pose]
                if rigid:
                    args += ["--rigid", str(rigid)]
                subprocess.run(args, check=True, capture_output=True)
                im = Image.open(o).convert("RGB")
            c = im.crop(b)
            c = c.resize((c.width * 3, c.height * 3), Image.LANCZOS)
            ImageDraw.Draw(c).text((4, 4), pose, fill=(255, 0, 0))
            tiles.append(c)
        rows.append(tiles)
width = max(sum(t.width for t in r) for r in rows)
sheet = Image.new("RGB", (width, sum(max(t.height for t in r) for r in rows)), "white")
y = 0
for r in rows:
    x = 0
    for t in r:
        sheet.paste(t, (x, y))
        x += t.width
    y += max(t.height for t in r)
scale = min(1.0, 1800 / width)
sheet = sheet.resize((int(sheet.width * scale), int(sheet.height * scale)), Image.LANCZOS)
sheet.quantize(256, dither=Image.Dither.NONE).save(out, optimize=True)
print(out, sheet.size)
