#!/usr/bin/env python3
"""Writes a 60 s, 25 fps, 512x512 timeline of the astronaut photo talking:
a Rhubarb-style lip-sync file of random mouth shapes (fixed seed), a blink
every 3 s, and ten expressions, each eased in over a second and held for
five (while the mouth talks, only the mouth and the jaw move). The clip
`mien bench` and BENCHMARKS.md call "the talking clip". Dev-only. Usage:
    tools/talking-clip.py DIR     (writes DIR/talk60.toml and DIR/talk60.tsv)
"""
import os
import random
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "."
root = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
os.makedirs(out, exist_ok=True)
random.seed(5)
t, cues = 0.0, []
while t < 60:
    cues.append(f"{t:.2f}\t{random.choice('ABCDEFGHX')}")
    t += random.choice([0.08, 0.12, 0.16, 0.2, 0.3])
cues.append("60.00\tX")
tsv = os.path.join(out, "talk60.tsv")
with open(tsv, "w") as f:
    f.write("\n".join(cues) + "\n")
expressions = ["smile", "happiness", "surprise", "smile", "sadness",
               "smile", "angry", "happiness", "smile", "neutral"]
keys = ""
for i, e in enumerate(expressions):
    keys += (f'[[keys]]\nat = {i * 6 + 1}\nexpression = "{e}"\namount = 0.6\n'
             f'ease = "sine-in-out"\n'
             f'[[keys]]\nat = {i * 6 + 6}\nexpression = "{e}"\namount = 0.6\n')
with open(os.path.join(out, "talk60.toml"), "w") as f:
    f.write(f'face = "{root}/tests/photos/astronaut.jpg"\n'
            f'landmarks = "{root}/tests/photos/astronaut.pts"\n'
            'fps = 25\nduration = 60.0\nsize = 512\nloop = false\n'
            'blink = { every = 3.0, seed = 2 }\n'
            f'lipsync = {{ file = "{os.path.abspath(tsv)}" }}\n' + keys)
print(os.path.join(out, "talk60.toml"))
