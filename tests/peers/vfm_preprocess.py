"""Reference preprocessing for radio_features: PIL's bilinear resize and NumPy normalisation.

    vfm_preprocess.py IMAGE.png WIDTH HEIGHT crop|pad OUT.f32 [MEAN_R MEAN_G MEAN_B STD_R STD_G STD_B]

Writes the model input 1x3xHxW as raw little-endian float32: x/255, then (x - mean)/std when given.
crop: the centred region of the input's aspect, resized with Image.resize(box=...); pad: the whole image
resized to fit, centred on zeros. PIL's BILINEAR is a separable triangle-filter convolution whose support
grows with the reduction (antialiased), rounded to 8 bits between the passes.
"""
import sys

import numpy as np
from PIL import Image

path, width, height, fit, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
norm = [float(v) for v in sys.argv[6:12]]
img = Image.open(path).convert("RGB")
w, h = img.size
tensor = np.zeros((3, height, width), np.float32)
if fit == "crop":
    if w * height > h * width:
        cw, ch = h * width / height, h
    else:
        cw, ch = w, w * height / width
    left, top = (w - cw) / 2, (h - ch) / 2
    resized = img.resize((width, height), Image.BILINEAR, box=(left, top, left + cw, top + ch))
    ox = oy = 0
else:
    s = min(width / w, height / h)
    rw, rh = min(max(round(w * s), 1), width), min(max(round(h * s), 1), height)
    resized = img.resize((rw, rh), Image.BILINEAR)
    ox, oy = (width - rw) // 2, (height - rh) // 2
x = np.asarray(resized, np.float32).transpose(2, 0, 1) / 255.0
if norm:
    mean = np.array(norm[:3], np.float32)[:, None, None]
    std = np.array(norm[3:], np.float32)[:, None, None]
    x = (x - mean) / std
tensor[:, oy:oy + x.shape[1], ox:ox + x.shape[2]] = x
tensor[None].astype("<f4").tofile(out)
