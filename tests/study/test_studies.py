"""Studies you can look at: dataset statistics, several evaluations side by side, disparity and error maps."""

import json

import numpy as np
import pytest
from conftest import run_cli
from PIL import Image

from clearstereo import sample_format
from clearstereo.colour import BAR_ROWS


def test_stats_hold_the_numbers_they_claim(tiny_dataset, tmp_path):
    res = run_cli("stats", tiny_dataset, "--out", tmp_path)
    assert res.returncode == 0, res.stderr
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert Image.open(tmp_path / "stats.png").size[0] > 600
    folders = sample_format.sample_folders(tiny_dataset)
    classes = np.concatenate([sample_format.read(f, "class_left").ravel() for f in folders])
    assert stats["samples"] == len(folders) and stats["pixels"] == classes.size
    for key, share in stats["class_pixel_share"].items():
        assert share == pytest.approx((classes == int(key.split()[0])).mean())
    layers = np.concatenate([(sample_format.read(f, "disp_left_layers")["disp"] > 0).sum(0).ravel() for f in folders])
    assert {int(k): v for k, v in stats["layers_per_pixel"].items()} == dict(zip(*map(list, np.unique(layers, return_counts=True))))
    families = [o["family"] for f in folders for o in json.loads((f / "scene.json").read_text())["objects"]]
    assert stats["object_families"] == {k: families.count(k) for k in set(families)}
    lum = [np.asarray(Image.open(f / "left.png"), float) @ [0.2126, 0.7152, 0.0722] for f in folders]
    assert stats["brightness_mean"] == pytest.approx(np.mean([x.mean() / 255 for x in lum]))
    for key, counts in stats["disparity_histograms"].items():  # every labelled pixel of the class lands in a bin
        label, c = key.split("/")
        name = "disp_left" if label == "first" else "disp_left_behind"
        n = sum(int(((sample_format.read(f, "class_left") == int(c[-1])) & (sample_format.read(f, name) > 0)).sum()) for f in folders)
        assert sum(counts) == n


def test_compare_puts_runs_side_by_side_and_maps_are_written(tiny_dataset, tmp_path):
    import torch

    from clearstereo.model.checkpoint import save_model
    from clearstereo.model.config import ModelConfig
    from clearstereo.model.stereo import StereoModel

    for seed in (0, 1):
        torch.manual_seed(seed)
        save_model(StereoModel(ModelConfig(mono_encoder=None, hidden_dims=(32, 32, 32))), tmp_path / f"m{seed}.pth")
        res = run_cli(
            "evaluate",
            "--checkpoint",
            tmp_path / f"m{seed}.pth",
            "--dataset",
            f"clearstereo={tiny_dataset}",
            "--iters",
            2,
            "--limit",
            2,
            "--out",
            tmp_path / f"r{seed}.json",
            "--save-predictions",
            tmp_path / f"pred{seed}",
            "--quiet",
        )
        assert res.returncode == 0, res.stderr
    maps = sorted(p.name for p in (tmp_path / "pred0" / "clearstereo").iterdir())
    assert maps == ["000000.pfm", "000000_disp.png", "000000_error.png", "000001.pfm", "000001_disp.png", "000001_error.png"]
    err = np.asarray(Image.open(tmp_path / "pred0" / "clearstereo" / "000000_error.png"))[:-BAR_ROWS]  # the colour bar below
    no_gt = sample_format.read(tiny_dataset / "scenes" / "000000", "disp_left") <= 0
    assert (err[no_gt] == 0).all() and err[~no_gt].any()
    res = run_cli(
        "compare", tmp_path / "r0.json", tmp_path / "r1.json", "--names", "seed0", "seed1", "--metric", "epe", "--out", tmp_path / "cmp"
    )
    assert res.returncode == 0, res.stderr
    assert "| region | seed0 | seed1 |" in res.stdout
    runs = [json.loads((tmp_path / f"r{k}.json").read_text())["results"][0]["summary"] for k in (0, 1)]
    row = next(line for line in res.stdout.splitlines() if line.startswith("| first/All |"))
    assert row == f"| first/All | {runs[0]['first/All']['epe']:.3f} | {runs[1]['first/All']['epe']:.3f} |"
    empty = [r for r, m in runs[0].items() if not m.get("images")]
    assert empty
    for region in empty:  # no pixels in any run: left out, never shown as a zero
        assert f"| {region} |" not in res.stdout
    assert (tmp_path / "cmp" / "compare_clearstereo_epe.png").is_file()
    bad = run_cli("compare", tmp_path / "r0.json", tmp_path / "pred0" / "clearstereo" / "000000.pfm")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
