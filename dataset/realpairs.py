"""Real stereo pairs with ground truth that a package on the index ships, written in their benchmark's layout so
the benchmark's reader reads them: a held-out set no generator made, usable with no download.

`motorcycle`: Middlebury 2014's Motorcycle at a quarter of its size (741x500, disparities 7-60 px), as
scikit-image ships it (`skimage.data.stereo_motorcycle`, the optional extra `real`), written as the 2014 layout
`<out>/Motorcycle/{im0.png, im1.png, disp0.pfm, calib.txt}` (no ground truth: +inf, as Middlebury writes it):

    clearstereo real motorcycle --out data/motorcycle
    clearstereo evaluate --checkpoint CKPT --dataset middlebury=data/motorcycle
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo.errors import UserError
from clearstereo.fileio import atomic_write_text, check_writable_dir, write_pfm, write_png

# scikit-image's calibration for its down-sampled images (its docstring): f, cx, cy, doffs in px, baseline in mm
MOTORCYCLE_CALIB = {"f": 994.978, "cx": 311.193, "cy": 254.877, "doffs": 31.086, "baseline": 193.001}
PAIRS = {"motorcycle": ("middlebury", "Motorcycle")}  # name -> (reader kind, scene folder)


def motorcycle() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(left, right, disparity) as scikit-image ships them (disparity not finite where there is no ground truth)."""
    try:
        from skimage import data
    except ImportError:
        raise UserError("the Motorcycle pair comes with scikit-image: pip install 'clearstereo[real]' (or scikit-image)") from None
    return data.stereo_motorcycle()


def write_pair(name: str, out: str | Path) -> Path:
    """Write real pair `name` into `out` in its benchmark's layout (each file written whole, then renamed);
    returns the scene folder. A folder already holding it is left as it is."""
    if name not in PAIRS:
        raise UserError(f"real pair {name!r}: unknown (available: {', '.join(PAIRS)})")
    check_writable_dir(out, "--out")
    scene = Path(out) / PAIRS[name][1]
    if (scene / "disp0.pfm").is_file():
        return scene
    left, right, disp = motorcycle()
    scene.mkdir(parents=True, exist_ok=True)
    c = MOTORCYCLE_CALIB
    h, w = disp.shape
    calib = (
        f"cam0=[{c['f']} 0 {c['cx']}; 0 {c['f']} {c['cy']}; 0 0 1]\n"
        f"cam1=[{c['f']} 0 {c['cx'] + c['doffs']}; 0 {c['f']} {c['cy']}; 0 0 1]\n"
        f"doffs={c['doffs']}\nbaseline={c['baseline']}\nwidth={w}\nheight={h}\nndisp={int(np.ceil(disp[np.isfinite(disp)].max() / 16) * 16)}\n"
    )
    write_png(scene / "im0.png", left)
    write_png(scene / "im1.png", right)
    atomic_write_text(scene / "calib.txt", calib)
    write_pfm(scene / "disp0.pfm", np.where(np.isfinite(disp), disp, np.inf))  # last: its presence means whole
    return scene
