#!/usr/bin/env python3
"""dlib's time per picture on the finder's test photos, the peer figure for
BENCHMARKS.md (dev-only; dlib is never a dependency of mien).

    pip install dlib-bin face-recognition-models pillow numpy
    python3 tools/finder-peer.py

Times dlib's HOG face detector (upsampling once, as reference-landmarks.py
runs it) plus its 68-point shape predictor, best of 10 runs per photo.
"""
import time
from pathlib import Path

import dlib
import face_recognition_models
import numpy as np
from PIL import Image

root = Path(__file__).resolve().parent.parent
detector = dlib.get_frontal_face_detector()
predictor = dlib.shape_predictor(face_recognition_models.pose_predictor_model_location())
for name in ["astronaut", "grace_hopper"]:
    pixels = np.asarray(Image.open(root / "tests/photos" / f"{name}.jpg").convert("RGB"))
    best = float("inf")
    for _ in range(10):
        t = time.perf_counter()
        faces = detector(pixels, 1)
        for f in faces:
            predictor(pixels, f)
        best = min(best, time.perf_counter() - t)
    print(f"{name}: dlib detect + 68 points {best * 1000:.1f} ms")
