"""References for farsight_satellite from libraries no one here wrote: Pillow (libtiff + libjpeg) decodes a
GeoTIFF's pixels, scikit-learn fits a PCA.

    satellite_reference.py decode IMAGE.tif OUT.rgb
        Writes the first image's pixels as raw RGB bytes, row by row; prints {"width", "height"}.
    satellite_reference.py pca IN.f32 ROWS CHANNELS DIM
        Fits sklearn.decomposition.PCA(DIM, svd_solver="full") on raw little-endian float32 rows; prints
        {"explained_variance_ratio", "explained_variance", "components", "mean"}.
"""
import json
import sys

import numpy as np


def decode(image, out):
    from PIL import Image

    with Image.open(image) as im:
        rgb = im.convert("RGB")
    np.asarray(rgb, np.uint8).tofile(out)
    print(json.dumps({"width": rgb.width, "height": rgb.height}))


def pca(inp, rows, channels, dim):
    from sklearn.decomposition import PCA

    x = np.fromfile(inp, "<f4").reshape(int(rows), int(channels)).astype(np.float64)
    p = PCA(int(dim), svd_solver="full").fit(x)
    print(
        json.dumps(
            {
                "explained_variance_ratio": p.explained_variance_ratio_.tolist(),
                "explained_variance": p.explained_variance_.tolist(),
                "components": p.components_.tolist(),
                "mean": p.mean_.tolist(),
            }
        )
    )


if __name__ == "__main__":
    {"decode": decode, "pca": pca}[sys.argv[1]](*sys.argv[2:])
