"""Rebuild ``tests/data/visp_luminance.json``: the reference C++ library's luminance feature.

    apt-get install -y libvisp-dev g++ pkg-config     # ViSP 3.5.0 on Debian
    python scripts/visp_luminance/make_fixture.py

Draws a deterministic 80x60 grey image, compiles ``visp_lum.cpp`` (``vpFeatureLuminance``
with px 100, py 110, u0 39.5, v0 29.5, Z 0.7: ``init``, ``setCameraParameters``,
``buildFrom``, ``get_s``, ``interaction``), runs it and writes the image, the camera, ViSP's
border, the pixels in its order, ``s`` and ``L`` (10 significant digits) as JSON.
``tests/features/test_scene_sets.py`` checks legvs's ``photometric`` set against it.
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE.parents[1] / "tests" / "data" / "visp_luminance.json"


def image() -> np.ndarray:
    """``(60, 80)`` uint8: ``128 + 50 sin(c/5) cos(r/7) + 20 sin((c + r)/11)``, rounded."""
    r, c = np.mgrid[0:60, 0:80].astype(float)
    g = 128 + 50 * np.sin(c / 5.0) * np.cos(r / 7.0) + 20 * np.sin((c + r) / 11.0)
    return np.clip(np.rint(g), 0, 255).astype(np.uint8)


def main() -> None:
    img = image()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "img.pgm").write_bytes(b"P5\n80 60\n255\n" + img.tobytes())
        flags = subprocess.run(["pkg-config", "--cflags", "--libs", "visp"], check=True,
                               capture_output=True, text=True).stdout.split()  # fmt: skip
        subprocess.run(["g++", "-O1", "-o", str(d / "visp_lum"), str(HERE / "visp_lum.cpp"),
                        *flags], check=True)  # fmt: skip
        subprocess.run([str(d / "visp_lum"), str(d / "img.pgm"), str(d / "out.txt")], check=True)
        rows = [line.split() for line in (d / "out.txt").read_text().splitlines()]
    meta = {r[0]: r[1:] for r in rows if r[0] != "p"}
    pixels = [r for r in rows if r[0] == "p"]

    def g(v: str) -> float:
        return float(f"{float(v):.10g}")

    out = {
        "visp_version": meta["version"][0],
        "image": img.astype(int).tolist(),
        "px": 100.0, "py": 110.0, "u0": 39.5, "v0": 29.5, "Z": 0.7,
        "border": int(meta["border"][0]),
        "pixels": [[int(r[1]), int(r[2])] for r in pixels],
        "s": [g(r[8]) for r in pixels],
        "L": [[g(v) for v in r[9:15]] for r in pixels],
    }  # fmt: skip
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, separators=(",", ":")))
    print(f"wrote {OUT}: {len(pixels)} pixels, ViSP {out['visp_version']}")


if __name__ == "__main__":
    main()
