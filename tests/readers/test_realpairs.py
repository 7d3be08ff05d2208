"""The real held-out pair: Middlebury's Motorcycle as scikit-image ships it, written in Middlebury 2014's layout,
read by the Middlebury reader as shipped, its disparity the benchmark's convention, and `evaluate` scoring it as a
hand computation does (on a crop, to keep the model's run small)."""

import json

import numpy as np
import pytest
from conftest import run_cli, small_model

from clearstereo.fileio import read_pfm, write_pfm, write_png
from clearstereo.training.readers import open_dataset

skimage_data = pytest.importorskip("skimage.data", reason="the real pair comes with scikit-image (the extra `real`)")


def test_motorcycle_is_written_in_middleburys_layout_and_read_as_shipped(tmp_path):
    res = run_cli("real", "motorcycle", "--out", tmp_path / "moto")
    assert res.returncode == 0, res.stderr
    scene = tmp_path / "moto" / "Motorcycle"
    assert sorted(p.name for p in scene.iterdir()) == ["calib.txt", "disp0.pfm", "im0.png", "im1.png"]
    assert "width=741\nheight=500\n" in (scene / "calib.txt").read_text()
    left, right, disp = skimage_data.stereo_motorcycle()
    (s,) = open_dataset("middlebury", str(tmp_path / "moto"))
    assert s["name"] == "Motorcycle" and np.array_equal(s["left"], left) and np.array_equal(s["right"], right)
    finite = np.isfinite(disp)
    assert 0.9 < finite.mean() < 0.95 and np.array_equal(s["valid"], finite)
    assert np.array_equal(s["disp"][finite], disp[finite]) and (s["disp"][~finite] == 0).all()
    # Middlebury's convention, x_right = x_left - d: the right view sampled there is the left view, the other sign not
    ys, xs = np.nonzero(finite)
    grey_l, grey_r = left.mean(2), right.mean(2)

    def mismatch(sign):
        xr = np.round(xs - sign * disp[ys, xs]).astype(int)
        ok = (xr >= 0) & (xr < disp.shape[1])
        return np.abs(grey_l[ys[ok], xs[ok]] - grey_r[ys[ok], xr[ok]]).mean()

    assert mismatch(1) < 10 < 3 * mismatch(1) < mismatch(-1)
    # a second run leaves the folder as it is
    before = (scene / "disp0.pfm").stat().st_mtime_ns
    assert run_cli("real", "motorcycle", "--out", tmp_path / "moto").returncode == 0
    assert (scene / "disp0.pfm").stat().st_mtime_ns == before


def test_evaluate_scores_a_crop_of_the_real_pair_as_a_hand_computation(tmp_path):
    """A 96x160 crop around the motorcycle, in the same layout; a random-weight model's prediction (saved by
    evaluate) scored by hand: EPE and bad-2 over the pixels with ground truth."""
    left, right, disp = skimage_data.stereo_motorcycle()
    crop = (slice(200, 296), slice(300, 460))
    scene = tmp_path / "crop" / "Motorcycle"
    scene.mkdir(parents=True)
    write_png(scene / "im0.png", left[crop])
    write_png(scene / "im1.png", right[crop])
    write_pfm(scene / "disp0.pfm", disp[crop])
    ckpt = small_model(tmp_path / "m.pth")
    res = run_cli(
        "evaluate",
        "--checkpoint",
        ckpt,
        "--dataset",
        f"middlebury={tmp_path / 'crop'}",
        "--iters",
        2,
        "--out",
        tmp_path / "r.json",
        "--save-predictions",
        tmp_path / "pred",
        "--quiet",
    )
    assert res.returncode == 0, res.stderr
    pred = read_pfm(tmp_path / "pred" / "middlebury" / "Motorcycle.pfm")
    gt = disp[crop].astype(np.float64)
    m = np.isfinite(gt)
    assert pred.shape == gt.shape and 0.5 < m.mean() < 1
    err = np.abs(pred[m] - gt[m])
    (r,) = json.loads((tmp_path / "r.json").read_text())["results"]
    assert r["summary"]["All"]["epe"] == pytest.approx(err.mean(), rel=1e-6)
    assert r["summary"]["All"]["bad2"] == pytest.approx((err > 2).mean() * 100, rel=1e-6)
