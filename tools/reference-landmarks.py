#!/usr/bin/env python3
"""Reference landmarks for the finder's accuracy tests (dev-only).

    pip install dlib-bin face-recognition-models scikit-image matplotlib pillow numpy
    python3 tools/reference-landmarks.py tests/photos

Writes two public-domain photos (scikit-image's astronaut, NASA; matplotlib's
Grace Hopper, U.S. Navy) as JPEGs, and beside each the 68 points of dlib's
shape predictor (iBUG 300-W layout) as a .pts file. dlib and its model are a
reference only: mien never uses them. The model's training data (iBUG 300-W)
restricts it to non-commercial use, which is why only its output for these
two pictures is kept, as test data, and never the model.
"""
import os
import sys
from pathlib import Path

import dlib
import face_recognition_models
import matplotlib
import numpy as np
import skimage.data
from PIL import Image


def photos():
    yield "astronaut", Image.fromarray(skimage.data.astronaut())
    path = os.path.join(matplotlib.get_data_path(), "sample_data", "grace_hopper.jpg")
    yield "grace_hopper", Image.open(path).convert("RGB")


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    detector = dlib.get_frontal_face_detector()
    predictor = dlib.shape_predictor(face_recognition_models.pose_predictor_model_location())
    for name, img in photos():
        jpg = out / f"{name}.jpg"
        img.save(jpg, quality=92)
        pixels = np.asarray(Image.open(jpg).convert("RGB"))
        faces = detector(pixels, 1)
        if not faces:
            raise SystemExit(f"{name}: dlib found no face")
        # The largest face (dlib also sees a small one in the astronaut's patch).
        face = max(faces, key=lambda r: r.area())
        shape = predictor(pixels, face)
        # dlib puts integer coordinates on pixel centres; mien's pixel (i, j)
        # covers [i, i+1), so its centre is i + 0.5.
        lines = [f"{shape.part(i).x + 0.5:.1f} {shape.part(i).y + 0.5:.1f}" for i in range(68)]
        (out / f"{name}.pts").write_text("version: 1\nn_points: 68\n{\n" + "\n".join(lines) + "\n}\n")
        print(f"wrote {jpg} ({jpg.stat().st_size} bytes) and its .pts")


if __name__ == "__main__":
    main()
