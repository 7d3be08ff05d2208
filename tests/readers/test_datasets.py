"""Dataset readers on fixture trees written in each dataset's published layout, metrics, augmentation."""

import layouts
import numpy as np
import pytest
from PIL import Image

from clearstereo.fileio import write_pfm
from clearstereo.training.augment import AugmentConfig, augment
from clearstereo.training.evaluation.evalset import resize_sample
from clearstereo.training.evaluation.regions import regions
from clearstereo.training.metrics import average, image_metrics
from clearstereo.training.mix import MixtureStream, PositionSampler, parse_spec
from clearstereo.training.readers import LayoutError, SampleError, open_dataset

RNG = np.random.default_rng(0)
H, W = 24, 40


def img(path, h=H, w=W):
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(RNG.integers(0, 255, (h, w, 3), dtype=np.uint8)).save(path)


def test_pfm_disparity_is_read_bottom_to_top(tmp_path):
    d = np.arange(H * W, dtype=np.float32).reshape(H, W)
    layouts.middlebury(tmp_path / "MiddEval3" / "trainingH", np.where(d > 900, np.inf, d), RNG, occluded_columns=5)
    ds = open_dataset("middlebury", tmp_path / "MiddEval3" / "trainingH")
    s = ds[0]
    assert s["disp"][0, 0] == 0 and s["disp"][1, 0] == W  # row 0 is the top row
    assert not s["valid"][-1, -1] and s["valid"][0, 0]  # inf = no ground truth
    assert s["occ"][:, :5].sum() == 0 and s["occ"][:, 5:].all()
    r = regions("middlebury", s)
    assert set(r) == {"All", "NonOcc", "Occ"}


def test_kitti_divides_by_256(tmp_path):
    root = tmp_path / "training"
    img(root / "image_2" / "000000_10.png")
    img(root / "image_3" / "000000_10.png")
    raw = np.zeros((H, W), np.uint16)
    raw[3, 4] = 256 * 17 + 128
    (root / "disp_occ_0").mkdir(parents=True)
    Image.fromarray(raw).save(root / "disp_occ_0" / "000000_10.png")
    s = open_dataset("kitti", root)[0]
    assert s["disp"][3, 4] == pytest.approx(17.5) and s["valid"].sum() == 1 and s["sparse"]
    root12 = tmp_path / "kitti12"
    img(root12 / "colored_0" / "000001_10.png")
    img(root12 / "colored_1" / "000001_10.png")
    (root12 / "disp_occ").mkdir(parents=True)
    Image.fromarray(raw).save(root12 / "disp_occ" / "000001_10.png")
    assert open_dataset("kitti", root12)[0]["disp"][3, 4] == pytest.approx(17.5)


def test_booster_layout_and_class_regions(tmp_path):
    disp = np.full((32, 48), 40.0, np.float32)
    disp[:4] = 0
    cat = np.zeros((32, 48), np.uint8)
    cat[:, 24:] = 3
    layouts.booster(tmp_path / "train" / "balanced", disp, cat, RNG)
    ds = open_dataset("booster", tmp_path / "train" / "balanced")
    q = resize_sample(ds[0], 0.25)  # the paper's quarter resolution: values x 0.25 too
    assert q["disp"].shape == (8, 12) and q["disp"][-1, 0] == pytest.approx(10.0)
    r = regions("booster", q)
    assert r["Trans"][1].sum() == r["class3"][1].sum() and r["Trans"][1][:, :6].sum() == 0
    assert r["All"][1].sum() == r["Trans"][1].sum() + r["NonTrans"][1].sum()
    assert not r["All"][1][0].any()  # GT 0 is invalid


def test_sceneflow_and_eth3d_and_transcene_layouts(tmp_path):
    sf = layouts.sceneflow(tmp_path / "sf", np.full((H, W), 7.0, np.float32), RNG)
    assert len(open_dataset("sceneflow", sf)) == 1 and len(open_dataset("sceneflow-test", sf)) == 1
    assert open_dataset("sceneflow-test", sf)[0]["disp"].mean() == 7.0
    eth = tmp_path / "two_view_training" / "delivery_area_1l"
    img(eth / "im0.png")
    img(eth / "im1.png")
    write_pfm(eth / "disp0GT.pfm", np.full((H, W), np.inf, np.float32))
    assert open_dataset("eth3d", tmp_path / "two_view_training")[0]["valid"].sum() == 0
    ts = tmp_path / "transcene"
    left = ts / "TRAIN" / "s1" / "v1" / "left" / "img" / "0001.jpg"
    img(left)
    img(ts / "TRAIN" / "s1" / "v1" / "right" / "img" / "0001.jpg")
    (left.parent.parent / "disparity").mkdir()
    write_pfm(left.parent.parent / "disparity" / "0001.pfm", np.full((H, W), 3.0, np.float32))
    assert open_dataset("transcene", ts)[0]["disp"].mean() == 3.0


def test_missing_root_and_corrupt_file_name_the_problem(tmp_path):
    with pytest.raises(LayoutError, match="expected <root>/<Scene>/"):
        open_dataset("booster", tmp_path / "nowhere")
    with pytest.raises(LayoutError, match="unknown"):
        open_dataset("imagenet", tmp_path)
    root = tmp_path / "training"
    img(root / "image_2" / "000000_10.png")
    img(root / "image_3" / "000000_10.png")
    (root / "disp_occ_0").mkdir(parents=True)
    (root / "disp_occ_0" / "000000_10.png").write_bytes(b"\x89PNG\r\n\x1a\n truncated")
    with pytest.raises(SampleError, match="disp_occ_0/000000_10.png"):
        open_dataset("kitti", root)[0]


def test_clearstereo_reader_both_labels(tiny_dataset):
    first = open_dataset("clearstereo", tiny_dataset)
    behind = open_dataset("clearstereo-behind", tiny_dataset)
    assert len(first) == 4
    differs = False
    for i in range(4):
        a, b = first[i], behind[i]
        glass = a["cls"] == 3
        assert np.array_equal(a["disp"][~glass], b["disp"][~glass])
        differs |= bool((a["disp"][glass] != b["disp"][glass]).any())
    assert differs
    r = regions("clearstereo", first[0])
    assert {"first/All", "behind/All", "first/class3", "behind/Trans"} <= set(r)


def test_metrics_against_hand_computed_values():
    gt = np.array([[1.0, 2.0], [3.0, 4.0]])
    pred = np.array([[1.5, 2.0], [6.5, 4.0]])
    m = image_metrics(pred, gt, np.ones_like(gt, bool))
    assert m["epe"] == pytest.approx((0.5 + 0 + 3.5 + 0) / 4)
    assert m["rmse"] == pytest.approx(np.sqrt((0.25 + 12.25) / 4))
    assert m["bad1"] == pytest.approx(25.0) and m["bad3"] == pytest.approx(25.0) and m["bad5"] == 0
    assert image_metrics(pred, gt, np.zeros_like(gt, bool)) is None
    avg = average([m, image_metrics(gt, gt, np.ones_like(gt, bool)), None])
    assert avg["epe"] == pytest.approx(m["epe"] / 2) and avg["images"] == 2  # per-image average


def test_mixture_is_deterministic_and_weighted(tiny_dataset, tmp_path):
    spec = [parse_spec(f"clearstereo={tiny_dataset}:3"), parse_spec(f"clearstereo-behind={tiny_dataset}:1")]
    assert spec[0].weight == 3 and str(spec[0].root) == str(tiny_dataset)
    cfg = AugmentConfig(crop=(32, 48), min_scale=0, max_scale=0)
    a, b = MixtureStream(spec, cfg, seed=5), MixtureStream(spec, cfg, seed=5)
    for p in (0, 7, 123):
        x, y = a[p], b[p]
        assert all(np.array_equal(x[k].numpy(), y[k].numpy()) for k in ("left", "right", "disp", "valid"))
    picks = [a._pick(p, 0)[0] is a.datasets[0] for p in range(400)]
    assert 0.65 < np.mean(picks) < 0.85
    r0 = list(PositionSampler(3, 0, 2, 2, 5))
    r1 = list(PositionSampler(3, 1, 2, 2, 5))
    assert r0 == [12, 13, 16, 17] and r1 == [14, 15, 18, 19] and not set(r0) & set(r1)
    with pytest.raises(LayoutError):
        parse_spec("clearstereo")


def test_augmentation_crops_scales_disparity_and_splats_sparse_gt():
    rng = np.random.default_rng(0)
    h, w = 60, 90
    left = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
    disp = np.full((h, w), 10.0, np.float32)
    cfg = AugmentConfig(crop=(32, 48), min_scale=0.5, max_scale=0.5, stretch_prob=0.0, spatial_prob=1.0)
    out = augment({"left": left, "right": left, "disp": disp, "valid": np.ones((h, w), bool)}, rng, cfg)
    assert out["left"].shape == (32, 48, 3) and out["disp"].shape == (32, 48)
    assert np.allclose(out["disp"], 10.0 * round(w * 2**0.5) / w, atol=1e-4)  # disparities scale with x
    valid = np.zeros((h, w), bool)
    valid[::7, ::7] = True
    sp = augment({"left": left, "right": left, "disp": disp * valid, "valid": valid, "sparse": True}, np.random.default_rng(1), cfg)
    assert sp["valid"].sum() > 0 and np.allclose(sp["disp"][sp["valid"]], 10.0 * round(w * 2**0.5) / w, atol=1e-4)
    assert (sp["disp"][~sp["valid"]] == 0).all()  # nothing interpolated between sparse samples


def test_sequence_loss_weights_and_non_finite_handling():
    import torch

    from clearstereo.training.loss import sequence_loss

    disp = torch.full((1, 1, 4, 4), 2.0)
    valid = torch.ones_like(disp, dtype=torch.bool)
    valid[..., 0, 0] = False
    p_final = -disp.clone()  # perfect
    p_early = torch.zeros_like(disp)  # off by 2 everywhere
    loss, stats = sequence_loss([p_early, p_final], disp, valid, gamma=0.9)
    assert float(loss) == pytest.approx(0.9**15 * 2.0)  # gamma' = 0.9^(15/(N-1)), weight gamma'^(N-1-i)
    assert stats["epe"] == 0
    far = disp.clone()
    far[..., 1, 1] = 800.0  # |gt| >= 700 is ignored
    loss2, _ = sequence_loss([-far], far, valid)
    assert float(loss2) == 0
    nan = torch.full_like(disp, float("nan"))
    assert float(sequence_loss([nan, p_final], disp, valid)[0]) == 0  # the non-finite prediction is skipped
    assert torch.isnan(sequence_loss([nan], disp, valid)[0])
