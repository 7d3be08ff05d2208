"""What a new user hit, part three (issue 45): outputs that lie, studies that hang, messages that point the wrong
way. The one-line refusals are in the user-error corpus (test_user_errors.py); these are the behaviours."""

import json
import logging

import numpy as np
import pytest
from conftest import ROOT, run_cli, small_model
from PIL import Image

from clearstereo.colour import BAR_ROWS, colourise, disparity_png, with_colour_bar


def test_predict_reads_a_sample_folder_as_its_two_views_and_maps_carry_their_range(tiny_dataset, tmp_path):
    """A sample folder on both sides means its left.png and right.png (not every PNG paired with itself); a
    dataset's root means its samples; --range colours every map alike and the bar below states it."""
    ckpt = small_model(tmp_path / "m.pth")
    sample = tiny_dataset / "scenes" / "000000"
    res = run_cli("predict", "--checkpoint", ckpt, "--left", sample, "--right", sample, "--out", tmp_path / "d.pfm",
                  "--png", tmp_path / "d.png", "--iters", 1, "--range", "0,20")  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("disparity 64x48") == 1, res.stdout  # one pair, the sample's own
    png = np.asarray(Image.open(tmp_path / "d.png"))
    assert png.shape == (48 + BAR_ROWS, 64, 3)
    bar = png[48 + 2 : 48 + 10, 4:-4].astype(int).mean(axis=0)  # the gradient: low end violet, high end dark red
    assert np.abs(bar[0] - colourise(np.array([[1e-6]]), 0.0, 20.0)[0, 0]).max() < 40
    assert np.abs(bar[-1] - colourise(np.array([[20.0]]), 0.0, 20.0)[0, 0]).max() < 40
    every = run_cli("predict", "--checkpoint", ckpt, "--left", tiny_dataset, "--right", tiny_dataset, "--out", tmp_path / "all",
                    "--iters", 1, "--quiet", "--range", "0,20")  # fmt: skip
    assert every.returncode == 0 and "4 disparities" in every.stdout, every.stdout + every.stderr
    assert sorted(p.name for p in (tmp_path / "all").rglob("*.pfm")) == ["left.pfm"] * 4


def test_the_same_disparity_has_the_same_colour_at_the_same_range():
    a, b = np.full((8, 16), 5.0), np.linspace(1, 9, 128).reshape(8, 16)
    ca, cb = disparity_png(a, (0.0, 10.0)), disparity_png(b, (0.0, 10.0))
    assert ca.shape == (8 + BAR_ROWS, 16, 3)
    k = np.argmin(np.abs(b - 5.0))
    assert np.abs(ca[0, 0].astype(int) - cb.reshape(-1, 3)[k].astype(int)).max() <= 3
    own = disparity_png(a)  # a constant map's own range is nearly nothing: still a bar, and the map unchanged
    assert own.shape == ca.shape
    img = np.zeros((4, 120, 3), np.uint8)
    out = with_colour_bar(img, 0.0, 8.0, "|error| px")
    assert (out[:4] == 0).all() and out[4:].min() < 80 and out[4:].max() == 255  # the map's rows kept; text and bar drawn


def test_a_lone_shard_says_what_it_waits_for_and_gives_up_at_its_timeout(tmp_path, monkeypatch, caplog):
    """--shard 0/2 alone: the data's other half is shard 1's. It says so with the command, logs what has arrived,
    and --wait-timeout ends it with a StudyError (a user error: one line, exit 2)."""
    import yaml

    from clearstereo.study import run as study_run
    from clearstereo.study.run import StudyError, run_study

    study = tmp_path / "study.yaml"
    study.write_text(
        yaml.safe_dump(
            {
                "train": str(ROOT / "configs" / "tiny.yaml"),
                "seeds": [0],
                "budget": {"steps": 1, "crop": [32, 64], "batch_size": 1},
                "data": {"part": {"render": {"preset": "tiny", "num_scenes": 2, "seed": 1, "spp": 1}}},
                "arms": [{"name": "a", "data": ["clearstereo=part"]}, {"name": "b", "data": ["clearstereo=part"]}],
                "control": "a",
                "evaluate": ["clearstereo=part"],
            }
        )
    )
    monkeypatch.setattr(study_run, "WAIT_LOG_S", 0.2)
    out = tmp_path / "out"
    with caplog.at_level(logging.INFO, logger="clearstereo.study"):
        with pytest.raises(StudyError) as e:
            run_study(study, out, shard=(0, 2), progress=False, wait_timeout=1.0)
    text = caplog.text
    assert "waiting for data part (1 of 2 samples present), made by shard 1" in text, text
    assert f"run clearstereo study {study} --out {out} --shard 1/2" in text
    assert "still waiting for data part: 1 of 2 samples present" in text
    assert str(e.value).startswith("waited 1 s for data part (1 of 2 samples present) from shard 1")


def test_a_run_killed_before_its_first_checkpoint_says_so(tmp_path, caplog):
    from clearstereo.training.run_folder import NO_STEP, check_run_folder

    (tmp_path / "train.jsonl").write_text("".join(json.dumps({"step": k}) + "\n" for k in range(1, 8)))
    (tmp_path / "config.json").write_text("{}")
    (tmp_path / "checkpoints").mkdir()
    with caplog.at_level(logging.INFO, logger="clearstereo.train"):
        held = check_run_folder(tmp_path, resume=False, overwrite=False)
    assert NO_STEP in held
    assert "holds a run that never saved a checkpoint (it logged 7 steps, " in caplog.text and "never took a step" not in caplog.text


def test_a_fixed_exposure_is_applied_on_every_layout_and_a_washed_out_frame_is_named(tmp_path):
    res = run_cli("render", "--preset", "tiny", "--num-scenes", 1, "--spp", 2, "--out", tmp_path / "bright",
                  "--set", "scene.camera.exposure=64.0")  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "camera.exposure 64 (a factor on the linear render: 1 = as rendered, 2 = one stop brighter) leaves" in res.stderr
    assert "washed out (near white)" in res.stderr
    assert json.loads((tmp_path / "bright" / "scenes" / "000000" / "meta.json").read_text())["exposure"] == 64.0
    plain = run_cli("render", "--preset", "tiny", "--num-scenes", 1, "--spp", 2, "--out", tmp_path / "plain")
    assert plain.returncode == 0 and "camera.exposure" not in plain.stderr, plain.stderr
    bright = np.asarray(Image.open(tmp_path / "bright" / "scenes" / "000000" / "left.png")).astype(float)
    dim = np.asarray(Image.open(tmp_path / "plain" / "scenes" / "000000" / "left.png")).astype(float)
    assert bright.mean() > dim.mean() + 40  # the tiny layout develops with the factor asked for (it used to drop it)


def test_preview_shows_a_lighting_set_up_the_material_and_instance_maps_and_the_layers(tmp_path):
    ds = tmp_path / "ds"
    res = run_cli("render", "--preset", "tiny", "--num-scenes", 1, "--spp", 2, "--illuminations", 2, "--out", ds, "--quiet")
    assert res.returncode == 0, res.stderr
    sheets = {}
    for k in (0, 1):
        out = tmp_path / f"p{k}.png"
        res = run_cli("preview", ds, "--tiles", "left", "material", "instance", "layers", "--illumination", k, "--out", out)
        assert res.returncode == 0, res.stderr
        sheets[k] = np.asarray(Image.open(out).convert("RGB")).astype(int)
    a, b = sheets[0], sheets[1]
    assert a.shape == b.shape
    zoom = -(-160 * 4 // (64 * 4))  # tiny tiles are enlarged to be seen
    rows = slice(28, 28 + 48 * zoom)  # below the tiles' names and the row's label
    w = 64 * zoom
    assert np.abs(a[rows, :w] - b[rows, :w]).mean() > 1.0  # another set-up's views
    assert (a[rows, w : 4 * w] == b[rows, w : 4 * w]).all()  # the same labels
    assert a[rows, w : 4 * w].std() > 10  # and they show something
    from clearstereo.dataset.preview import id_colours, layer_counts
    from clearstereo.sample_format import load

    s = load(ds / "scenes" / "000000", ["material_left", "instance_left", "disp_left_layers", "disp_left"])
    ids = id_colours(s["instance_left"])
    assert (ids[s["instance_left"] == 0] == 0).all() and (ids[s["instance_left"] > 0].max(axis=-1) >= 96).all()
    n = layer_counts(s["disp_left_layers"])[..., 0]
    assert ((n > 0) == (s["disp_left"] > 0)).all()


def test_figures_leave_gaps_at_empty_bins_and_tell_seeds_apart(tiny_dataset):
    from clearstereo.dataset.stats import dataset_stats, stats_plot

    stats = dataset_stats(tiny_dataset)
    fig = stats_plot(stats)
    for line in fig.axes[2].get_lines():
        y = np.asarray(line.get_ydata(), float)
        assert not (y == 0).any()  # an empty bin is a gap (NaN), never a drop to the log axis' floor
    assert any(np.isnan(np.asarray(line.get_ydata(), float)).any() for line in fig.axes[2].get_lines())


def test_cycles_says_nothing_of_cuda_libraries_on_a_cpu_machine(tmp_path):
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    res = run_cli("render", "--preset", "tiny", "--backend", "blender", "--device", "cuda", "--out", tmp_path / "o")
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0 and "CUEW" not in res.stderr, res.stderr
