"""Small fixture trees in each dataset's published layout (random images, constant or given disparities)."""

import numpy as np
from PIL import Image

from clearstereo.fileio import write_pfm


def img(path, h, w, rng):
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(rng.integers(0, 255, (h, w, 3), dtype=np.uint8)).save(path)


def sceneflow(root, disp, rng, splits=("TRAIN", "TEST"), frames=1):
    """FlyingThings3D: frames_cleanpass/<split>/A/0000/{left,right}/NNNN.png, disparity/... .pfm."""
    h, w = disp.shape
    for split in splits:
        for k in range(frames):
            for side in ("left", "right"):
                img(root / "flying3d" / "frames_cleanpass" / split / "A" / "0000" / side / f"{6 + k:04d}.png", h, w, rng)
            d = root / "flying3d" / "disparity" / split / "A" / "0000" / "left"
            d.mkdir(parents=True, exist_ok=True)
            write_pfm(d / f"{6 + k:04d}.pfm", disp)
    return root


def booster(root, disp, cat, rng, scenes=("Bathroom",)):
    """Booster train/balanced: <Scene>/camera_00/im0.png, camera_02/im0.png, disp_00.npy, mask_00.png, mask_cat.png."""
    h, w = disp.shape
    for name in scenes:
        scene = root / name
        img(scene / "camera_00" / "im0.png", h, w, rng)
        img(scene / "camera_02" / "im0.png", h, w, rng)
        np.save(scene / "disp_00.npy", disp)
        Image.fromarray(cat).save(scene / "mask_cat.png")
        Image.fromarray(np.full((h, w), 255, np.uint8)).save(scene / "mask_00.png")
    return root


def middlebury(root, disp, rng, scenes=("Adiron",), occluded_columns=0):
    """MiddEval3 trainingH: <Scene>/im0.png, im1.png, disp0GT.pfm, mask0nocc.png (255 visible, 128 occluded)."""
    h, w = disp.shape
    for name in scenes:
        scene = root / name
        img(scene / "im0.png", h, w, rng)
        img(scene / "im1.png", h, w, rng)
        write_pfm(scene / "disp0GT.pfm", disp)
        mask = np.full((h, w), 255, np.uint8)
        mask[:, :occluded_columns] = 128
        Image.fromarray(mask).save(scene / "mask0nocc.png")
    return root
