"""What a new user hit (issue 17): results kept apart, moved datasets that heal and grow, folders that are not
ours left alone, retries after a failed start, help and messages that say what is used, readable figures."""

import json
import re
import shutil

import numpy as np
import pytest
from conftest import DOC_PAGES, ROOT, docs_text, moved_and_repaired, run_cli, small_model, train_args
from PIL import Image

TINY = ["--preset", "tiny", "--spp", "2"]


def test_predict_over_many_folders_keeps_every_result(tmp_path):
    """The README's Middlebury example: trainingH/*/im0.png gives one PFM and PNG per scene folder."""
    ckpt = small_model(tmp_path / "m.pth")
    rng = np.random.default_rng(0)
    for scene in ("Adirondack", "Jadeplant", "Motorcycle"):
        (tmp_path / "trainingH" / scene).mkdir(parents=True)
        for name in ("im0.png", "im1.png"):
            Image.fromarray(rng.integers(0, 255, (32, 64, 3), dtype=np.uint8)).save(tmp_path / "trainingH" / scene / name)
    res = run_cli(
        "predict", "--checkpoint", ckpt, "--left", f"{tmp_path}/trainingH/*/im0.png", "--right", f"{tmp_path}/trainingH/*/im1.png",
        "--out", tmp_path / "preds", "--iters", 1, "--quiet",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    written = sorted(str(p.relative_to(tmp_path / "preds")) for p in (tmp_path / "preds").rglob("*.*"))
    assert written == [f"{s}/im0.{e}" for s in ("Adirondack", "Jadeplant", "Motorcycle") for e in ("pfm", "png")]
    assert "3 disparities" in res.stdout
    one = run_cli(
        "predict", "--checkpoint", ckpt, "--left", tmp_path / "trainingH/Jadeplant/im0.png", "--right",
        tmp_path / "trainingH/Jadeplant/im1.png", "--out", tmp_path / "one.pfm", "--png", tmp_path / "one.png", "--iters", 1,
    )  # fmt: skip
    assert one.returncode == 0 and (tmp_path / "one.pfm").is_file() and (tmp_path / "one.png").is_file(), one.stderr
    deep = run_cli(
        "predict", "--checkpoint", ckpt, "--left", f"{tmp_path}/**/trainingH/*/im0.png", "--right", f"{tmp_path}/**/trainingH/*/im1.png",
        "--out", tmp_path / "deep", "--iters", 1, "--quiet",
    )  # fmt: skip
    assert deep.returncode == 0 and "3 disparities" in deep.stdout, deep.stdout + deep.stderr  # '**' descends


def test_saved_predictions_keep_the_folders_of_their_images(tmp_path):
    """evaluate --save-predictions names each file as predict does: Booster's Bathroom/im0.png -> Bathroom/im0.pfm."""
    import layouts

    ckpt = small_model(tmp_path / "m.pth")
    disp, cat = np.full((128, 192), 8.0, np.float32), np.full((128, 192), 3, np.uint8)  # 32x48 at quarter size
    layouts.booster(tmp_path / "balanced", disp, cat, np.random.default_rng(0), scenes=("Bathroom", "Kitchen"))
    res = run_cli("evaluate", "--checkpoint", ckpt, "--dataset", f"booster={tmp_path / 'balanced'}", "--iters", 1,
                  "--out", tmp_path / "r.json", "--save-predictions", tmp_path / "pred", "--quiet")  # fmt: skip
    assert res.returncode == 0, res.stderr
    written = sorted(str(p.relative_to(tmp_path / "pred")) for p in (tmp_path / "pred").rglob("*.*"))
    assert written == [f"booster/{s}/im0{e}" for s in ("Bathroom", "Kitchen") for e in (".pfm", "_disp.png", "_error.png")], written


def test_a_moved_dataset_repairs_and_grows_without_its_asset_folders(tmp_path):
    """Photo textures from a folder; the dataset moves, the folder is deleted: check --repair re-renders a
    damaged sample byte-identically and a larger --num-scenes adds samples with the same picks."""
    from clearstereo import sample_format

    photos = tmp_path / "photos"
    photos.mkdir()
    rng = np.random.default_rng(1)
    for k in range(3):
        Image.fromarray(rng.integers(0, 255, (16, 16, 3), dtype=np.uint8)).save(photos / f"p{k}.png")
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("preset: tabletop\nscene:\n  width: 48\n  height: 32\n  materials:\n    texture_dir: photos\n    photo_share: 1.0\n")
    common = ["--config", cfg, "--spp", 4, "--seed", 4, "--quiet"]
    out = tmp_path / "ds"
    assert run_cli("render", *common, "--num-scenes", 2, "--out", out).returncode == 0
    reference = tmp_path / "reference"  # the same dataset grown in place, for comparison
    assert run_cli("render", *common, "--num-scenes", 3, "--out", reference).returncode == 0
    moved = moved_and_repaired(out, tmp_path, photos)
    grown = run_cli("render", *common, "--num-scenes", 3, "--out", moved)
    assert grown.returncode == 0, grown.stderr
    for i in range(3):
        for name in ("scene.json", *sample_format.GT_FILES, "left.png"):
            a = (moved / "scenes" / f"{i:06d}" / name).read_bytes()
            assert a == (reference / "scenes" / f"{i:06d}" / name).read_bytes(), (i, name)


def test_render_leaves_a_folder_that_is_not_a_dataset_alone(tmp_path):
    mine = tmp_path / "textures"
    mine.mkdir()
    (mine / "wood.png").write_bytes(b"user's file")
    res = run_cli("render", *TINY, "--num-scenes", 1, "--out", mine, "--quiet")
    assert res.returncode == 2 and "not a clearstereo dataset (wood.png)" in res.stderr
    assert sorted(p.name for p in mine.iterdir()) == ["wood.png"]
    res = run_cli("render", *TINY, "--num-scenes", 1, "--out", mine, "--overwrite", "--quiet")
    assert res.returncode == 0, res.stderr
    assert (mine / "wood.png").read_bytes() == b"user's file" and (mine / "scenes" / "000000").is_dir()
    assert run_cli("render", *TINY, "--num-scenes", 2, "--out", tmp_path / "new", "--quiet").returncode == 0
    assert run_cli("render", *TINY, "--num-scenes", 3, "--out", tmp_path / "new", "--quiet").returncode == 0  # a dataset grows


def test_a_training_run_that_failed_at_start_does_not_block_its_retry(tiny_dataset, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(tiny_dataset, bad)
    for f in (bad / "scenes").glob("*/disp_left.pfm"):
        f.write_bytes(b"broken")
    out = tmp_path / "run"
    res = run_cli(*train_args(bad, out))
    assert res.returncode != 0
    assert not any((out / "checkpoints").glob("*.pt*"))
    res = run_cli(*train_args(tiny_dataset, out))  # the same command on good data: starts again
    assert res.returncode == 0, res.stderr[-1500:]
    assert (out / "checkpoints" / "trainer_state.pt").is_file()
    assert [json.loads(r)["step"] for r in (out / "train.jsonl").read_text().splitlines()] == [1]
    res = run_cli(*train_args(tiny_dataset, out))  # a run that took a step is never replaced silently
    assert res.returncode == 2 and "holds a run" in res.stderr


def test_pinning_the_variant_the_automatic_choice_took_continues_the_dataset(tiny_dataset, tmp_path):
    ds = tmp_path / "ds"
    shutil.copytree(tiny_dataset, ds)
    variant = json.loads((ds / "manifest.json").read_text())["renderer"]["variant"]
    res = run_cli("render", "--preset", "tiny", "--seed", 7, "--spp", 8, "--num-scenes", 5, "--variant", variant, "--out", ds, "--quiet")
    assert res.returncode == 0, res.stderr
    assert (ds / "scenes" / "000004").is_dir()


def _parser_flags():
    import argparse

    from clearstereo.cli import build_parser

    p = build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return p, {name: sp for name, sp in sub.choices.items()}


def test_help_shows_the_value_used_never_none_and_never_twice():
    import argparse

    _, subs = _parser_flags()
    for name, sp in subs.items():
        text = sp.format_help()
        assert "(default: None)" not in text, name
        for action in sp._actions:
            h = action.help or ""
            assert h.count("default") <= 1, (name, action.option_strings)
            if action.option_strings and not action.required and not isinstance(action, (argparse._StoreTrueAction, argparse._HelpAction)):
                formatted = sp._get_formatter()._get_help_string(action)
                assert "default" in formatted, (name, action.option_strings, h)


@pytest.mark.parametrize("page", [p.relative_to(ROOT).as_posix() for p in DOC_PAGES])
def test_every_command_and_flag_a_page_names_exists(page):
    """`clearstereo SUB ... --flag` in a page's commands (the README and each of docs/), `python bench/X.py ...
    --flag`, and every --flag its prose names exist in the parser they belong to; every page names some."""
    _check_flags((ROOT / page).read_text(), least=0 if page == "docs/contributing.md" else 3)


def test_every_flag_the_messages_name_exists():
    """Every --flag a message of the package names exists in the parser it belongs to."""
    _check_flags("", least=0)


def _check_flags(readme: str, least: int) -> None:
    import subprocess
    import sys

    top, subs = _parser_flags()
    known = {name: set(sp._option_string_actions) | set(top._option_string_actions) for name, sp in subs.items()}
    every = set().union(*known.values())
    checked = 0
    commands = [c for b in re.findall(r"```bash\n(.*?)```", readme, re.S) for c in b.replace("\\\n", " ").splitlines()]
    commands += [c.replace("\n", " ") for c in re.findall(r"`(clearstereo [^`]*)`", readme)]  # in the prose
    for command in commands:
        for m in re.finditer(r"clearstereo (\w[\w-]*)(.*?)(?=&&|\||$|#)", command):
            sub, rest = m.group(1), m.group(2)
            assert sub in known or sub.isupper(), f"`clearstereo {sub}` is no subcommand: {command}"  # SUB: a placeholder
            if sub in known:
                for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", rest):
                    assert flag in known[sub], (sub, flag, command)
                    checked += 1
    benches = {}
    for m in re.finditer(r"python bench/(\w+)\.py([^`\n]*)", readme):
        script, rest = m.group(1), m.group(2)
        if script not in benches:
            res = subprocess.run([sys.executable, str(ROOT / "bench" / f"{script}.py"), "--help"], capture_output=True, text=True)
            assert res.returncode == 0, (script, res.stderr)
            benches[script] = set(re.findall(r"--[a-z][a-z0-9-]*", res.stdout))
        for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", rest):
            assert flag in benches[script], (script, flag)
            checked += 1
    external = {"--array", "--nproc_per_node", "--index-url", "--cpus-per-task", "--time"}  # sbatch, torchrun, pip
    for flag in re.findall(r"`(--[a-z][a-z0-9_-]*)", readme):  # flags named in the prose
        assert flag in every or flag in external or any(flag in b for b in benches.values()), flag
        checked += 1
    assert checked >= least, checked
    if readme:
        return
    for folder in ("clearstereo", "scenes", "materials", "groundtruth", "render", "training", "model"):
        for path in (ROOT / folder).rglob("*.py"):
            for literal in _message_strings(path):
                for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", literal):
                    assert flag in every or flag in GIT_FLAGS or flag == "--help", (str(path.relative_to(ROOT)), flag, literal)


GIT_FLAGS = {"--porcelain", "--untracked-files"}  # git's, in the command clearstereo.provenance runs


def _message_strings(path):
    """The string constants of a module that are not docstrings (messages, help texts, log lines)."""
    import ast

    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)) and ast.get_docstring(node) is not None:
            docs.add(id(node.body[0].value))
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]


def test_a_plain_number_where_a_range_is_expected_is_that_constant():
    from clearstereo.dataset.config import load_config

    cfg = load_config("room", sets=["scene.camera.baseline=0.1", "scene.lights.environment_intensity=1.0"])
    assert cfg.scene.camera.baseline == (0.1, 0.1) and cfg.scene.lights.environment_intensity == (1.0, 1.0)


def test_verbose_logs_are_ours_and_torchrun_ranks_beyond_0_are_quiet(tiny_dataset, tmp_path):
    import os
    import subprocess
    import sys

    res = run_cli("-v", "stats", tiny_dataset, "--out", tmp_path / "st")
    assert res.returncode == 0 and "STREAM" not in res.stderr and "PIL" not in res.stderr and "findfont" not in res.stderr
    env = {**os.environ, "RANK": "1"}
    res = subprocess.run(
        [sys.executable, "-m", "clearstereo", "render", *TINY, "--num-scenes", "1", "--out", str(tmp_path / "r")],
        capture_output=True, text=True, env=env, cwd=ROOT,
    )  # fmt: skip
    assert res.returncode == 0 and "done: rendered" not in res.stderr, res.stderr


def test_evaluate_tables_have_the_documented_order():
    from clearstereo.training.evaluation.regions import region_order

    names = ["behind/material:water", "first/class2", "behind/All", "first/material:clear_glass", "first/All", "first/Trans", "All"]
    assert sorted(names, key=region_order) == [
        "All",
        "first/All",
        "first/Trans",
        "first/class2",
        "first/material:clear_glass",
        "behind/All",
        "behind/material:water",
    ]


@pytest.mark.parametrize("tiles", [["left", "disparity"], ["left", "right", "disparity", "behind", "class", "occlusion"]])
def test_preview_legend_names_only_what_is_shown(tiny_dataset, tmp_path, tiles):
    from clearstereo.dataset.preview import _legend

    legend = np.asarray(_legend(640, tuple(tiles)))
    rows = (legend < 200).any(axis=(1, 2))  # lines that hold ink
    expected = 1 + ("class" in tiles) * 2 + ("occlusion" in tiles)
    blocks = np.count_nonzero(np.diff(rows.astype(int)) == 1) + int(rows[0])
    assert blocks == expected  # one separate line per entry: nothing drawn over anything
    res = run_cli("preview", tiny_dataset, "--out", tmp_path / "p.png", "--tiles", *tiles)
    assert res.returncode == 0, res.stderr


def test_stats_and_compare_figures_have_no_colliding_or_cut_text(tiny_dataset):
    """stats.png and a compare chart of a clearstereo evaluation with many material regions: no two texts overlap
    and none leaves the figure; compare groups regions into panels and leaves empty regions out."""
    from clearstereo import figures
    from clearstereo.dataset.stats import dataset_stats, stats_plot
    from clearstereo.training.evaluation.charts import compare_plot
    from clearstereo.training.evaluation.tables import compare_table

    stats = dataset_stats(tiny_dataset)
    stats["placed_families"] = {f"family_with_a_long_name_{k}": k for k in range(14)}  # a room's many families
    assert figures.text_overlaps(stats_plot(stats)) == []
    regions = ["All", "Trans", "NonTrans", "class0", "class1", "class2", "class3"] + [f"material:template_{k}" for k in range(30)]
    summary = {
        f"{lab}/{r}": {"images": 0 if r == "class1" else 2, "epe": 1.0 + k / 10}
        for lab in ("first", "behind")
        for k, r in enumerate(regions)
    }
    runs = {name: [{"dataset": "clearstereo", "summary": summary}] for name in ("base", "tuned")}
    _, data = compare_table(runs, "epe")
    rows = data["clearstereo"]
    assert "first/class1" not in rows and len(rows) == 2 * (len(regions) - 1)
    fig = compare_plot(rows, "epe", list(runs), "clearstereo")
    assert len(fig.axes) == 2 * (1 + 3)  # first surface / behind glass: classes, then 30 materials over 3 panels
    assert figures.text_overlaps(fig) == []
    # one legend above the panels (none over the bars), and a panel of one region keeps the bars' width
    assert len(fig.legends) == 1 and all(a.get_legend() is None for a in fig.axes)
    assert len({a.get_xlim() for a in fig.axes}) == 1
    one = compare_plot({"first/material:glass": {"base": 1.0, "tuned": 2.0}}, "epe", list(runs), "clearstereo")
    bar = one.axes[0].patches[0]
    assert bar.get_width() / np.diff(one.axes[0].get_xlim())[0] < 0.15


@pytest.fixture(scope="module")
def small_room(tmp_path_factory):
    """One room pair at 48x27, 1 spp, for tests that read a room dataset and do not change it."""
    ds = tmp_path_factory.mktemp("room") / "room"
    res = run_cli("render", "--preset", "room", "--num-scenes", 1, "--width", 48, "--height", 27, "--spp", 1, "--out", ds, "--quiet")
    assert res.returncode == 0, res.stderr
    return ds


def test_a_room_dataset_of_the_old_texture_rule_names_the_setting_to_go_on(small_room, tmp_path):
    """Textures now follow the render width ("auto"); a dataset made when 1280 was the default says what to pass."""
    ds = tmp_path / "old"
    shutil.copytree(small_room, ds)
    manifest = json.loads((ds / "manifest.json").read_text())
    manifest["config"]["scene"]["materials"]["texel_width"] = 1280
    (ds / "manifest.json").write_text(json.dumps(manifest))
    grow = ["render", "--preset", "room", "--num-scenes", 2, "--width", 48, "--height", 27, "--spp", 1, "--out", ds, "--quiet"]
    res = run_cli(*grow)
    assert res.returncode == 2 and "pass --set scene.materials.texel_width=1280 to go on with it" in res.stderr, res.stderr
    assert not (ds / "scenes" / "000001").exists()


def test_a_mitsuba_dataset_of_the_old_estimators_is_not_mixed_with_the_new(small_room, tmp_path):
    """Issue 32: guides at 4 spp, lights picked by contribution, our integrator for media and stratified samples
    are Mitsuba's defaults now; a dataset whose manifest predates them (16, uniform, volpath, independent) is not
    grown with the new ones, and the refusal says what to pass; passing it grows the dataset as it was rendered.
    The room's default spp went down too: a dataset rendered at the preset's 16 goes on at 16."""
    ds = tmp_path / "old"
    shutil.copytree(small_room, ds)
    manifest = json.loads((ds / "manifest.json").read_text())
    for key in ("guide_spp", "light_sampling", "media", "sampler"):
        del manifest["config"][key]
    (ds / "manifest.json").write_text(json.dumps(manifest))
    grow = ["render", "--preset", "room", "--num-scenes", 2, "--width", 48, "--height", 27, "--out", ds, "--quiet"]
    res = run_cli(*grow, "--spp", 1)
    old = ["--set", "guide_spp=16", "--set", "light_sampling=uniform", "--set", "media=volpath", "--set", "sampler=independent"]
    assert res.returncode == 2 and f"pass {' '.join(old)} to go on with it" in res.stderr, res.stderr
    assert not (ds / "scenes" / "000001").exists()
    res = run_cli(*grow, "--spp", 1, *old)
    assert res.returncode == 0, res.stderr
    renderer = json.loads((ds / "scenes" / "000001" / "meta.json").read_text())["renderer"]
    assert (renderer["light_sampling"], renderer["media"], renderer["sampler"], renderer["guide_spp"]) == (
        "uniform",
        "volpath",
        "independent",
        16,
    )
    manifest = json.loads((ds / "manifest.json").read_text())
    manifest["config"]["spp"], manifest["renderer"]["spp"] = None, 16
    (ds / "manifest.json").write_text(json.dumps(manifest))
    res = run_cli(*grow, *old, "--num-scenes", 3)
    assert res.returncode == 2 and "pass --spp 16 to go on with it" in res.stderr, res.stderr


def test_stats_count_things_placed_and_draw_behind_only_where_it_differs(small_room):
    """Issue 30: 'objects per family' counted walls, lights and parts; 8 disparity curves overlapped, first and
    behind identical for opaque classes. Now: things placed (one per compound), behind drawn where it differs;
    evaluate's table leaves out materials with no pixels; the colour map's low end is no near-black."""
    from clearstereo.colour import colourise
    from clearstereo.dataset.stats import dataset_stats, stats_plot
    from clearstereo.training.evaluation.tables import markdown_table

    ds = small_room
    stats = dataset_stats(ds)
    scene = json.loads((ds / "scenes" / "000000" / "scene.json").read_text())
    heads = [o for o in scene["objects"] if not any(o["name"].startswith(q["name"] + "_") for q in scene["objects"])]
    assert not {"wall", "floor", "furniture", "light"} & set(stats["placed_families"])
    assert {"wall", "floor", "furniture"} <= set(stats["object_families"])
    assert 0 < stats["placed_per_sample"] < len(heads) < stats["objects_per_sample"]
    # the glass placed, by design: each one a thing placed, the share not round a share
    assert 0 < stats["transparent_objects"] == sum(stats["transparent_designs"].values()) <= stats["placed_per_sample"] * stats["samples"]
    assert 0.0 <= stats["not_revolved_share"] <= 1.0
    fig = stats_plot(stats)
    curves = [line.get_label() for line in fig.axes[2].get_lines()]
    hists = stats["disparity_histograms"]
    for c in range(3):
        same = hists[f"behind/class{c}"] == hists[f"first/class{c}"]
        assert (f"behind class{c}" in curves) == (not same and sum(hists[f"behind/class{c}"]) > 0)
    summary = {"All": {"images": 1, "epe": 1.0}, "material:glass_a": {"images": 1, "epe": 2.0}, "material:steel": {"images": 0}}
    table = markdown_table([{"dataset": "clearstereo", "resolution": "full", "iters": 2, "summary": summary}])
    assert "| material:glass_a | 1 |" in table and "material:steel" not in table and "1 material regions with no pixels" in table
    low = colourise(np.array([[1.0]]), 1.0, 2.0)[0, 0].astype(float)
    assert low @ [0.2126, 0.7152, 0.0722] > 60 and low.max() > 150  # a clear violet, not the black of "no value"


def test_a_dataset_keeps_its_own_preview_and_stats_and_still_grows_and_repairs(tmp_path):
    """Issue 30: `preview` and `stats` write into the dataset by default; growing it and `check --repair` go on."""
    ds = tmp_path / "ds"
    assert run_cli("render", *TINY, "--num-scenes", 1, "--out", ds, "--quiet").returncode == 0
    assert run_cli("preview", ds).returncode == 0 and run_cli("stats", ds).returncode == 0
    res = run_cli("render", *TINY, "--num-scenes", 2, "--out", ds, "--quiet")
    assert res.returncode == 0 and "2 of 2 present" in res.stderr, res.stderr
    shutil.rmtree(ds / "scenes" / "000001")
    res = run_cli("check", ds, "--repair", "--quiet")
    assert res.returncode == 0 and "repaired 1 samples: 000001" in res.stdout, res.stdout + res.stderr
    assert {"preview.png", "stats.json", "stats.png"} <= {p.name for p in ds.iterdir()}
    res = run_cli("preview", ds, "--out", tmp_path / "sheet.jpg")  # the bytes the name promises
    assert res.returncode == 0 and (tmp_path / "sheet.jpg").read_bytes()[:3] == b"\xff\xd8\xff"

    # a dataset made with one Mitsuba variant says which flag continues it
    manifest = json.loads((ds / "manifest.json").read_text())
    manifest["renderer"]["variant"] = "scalar_spectral"
    (ds / "manifest.json").write_text(json.dumps(manifest))
    res = run_cli("render", *TINY, "--num-scenes", 3, "--out", ds, "--quiet")
    assert res.returncode == 2 and "pass --variant scalar_spectral to go on with it" in res.stderr, res.stderr


def test_evaluate_writes_its_results_into_a_folder_that_does_not_exist(tiny_dataset, tmp_path):
    ckpt = small_model(tmp_path / "m.pth")
    out = tmp_path / "res" / "deeper" / "a.json"
    res = run_cli(
        "evaluate", "--checkpoint", ckpt, "--dataset", f"clearstereo={tiny_dataset}", "--iters", 1, "--limit", 1, "--out", out, "--quiet"
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(out.read_text())["results"][0]["dataset"] == "clearstereo"


def test_a_wheel_llvm_is_handed_to_drjit_unless_the_user_chose_one(tmp_path):
    """Issue 30: without a system LLVM >= 16, the llvm-nanobind wheel's libLLVM (the `llvm` extra) gives llvm_ad_rgb."""
    import os
    import subprocess
    import sys

    libs = tmp_path / "site" / "llvm_nanobind.libs"
    libs.mkdir(parents=True)
    (tmp_path / "site" / "llvm").mkdir()  # the wheel's package (its extension module stands in as a plain file)
    (tmp_path / "site" / "llvm" / "__init__.py").write_text("")
    (libs / "libLLVM-a6b1.so.21.1").write_bytes(b"")
    code = "import os; from clearstereo.render.backends.llvm import use_bundled_llvm; use_bundled_llvm(); print(os.environ.get('DRJIT_LIBLLVM_PATH'))"
    env = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"} | {"PYTHONPATH": str(tmp_path / "site")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == str(libs / "libLLVM-a6b1.so.21.1"), out.stderr
    out = subprocess.run([sys.executable, "-c", code], env=env | {"DRJIT_LIBLLVM_PATH": "/opt/mine.so"}, capture_output=True, text=True)
    assert out.stdout.strip() == "/opt/mine.so"


def test_the_readme_shows_the_folder_each_reader_expects():
    """Issue 30: the Booster layout was only in an error message."""
    from clearstereo.training.readers import READERS

    readme = docs_text()
    for kind, reader in READERS.items():
        assert f"| `{kind}` | `{reader.layout}` |" in readme, kind


def test_colour_maps_draw_missing_values_black():
    """A prediction with NaN (an untrained model on an image too small for it) is drawn, not a crash: black there."""
    from clearstereo.colour import colourise

    img = colourise(np.array([[np.nan, np.inf, -1.0, 0.0, 2.0, 9.0]]), 1.0, 8.0)
    assert (img[0, :4] == 0).all() and img[0, 4].any() and img[0, 5].any() and img.dtype == np.uint8


def test_the_readme_is_a_front_door_and_every_page_it_links_is_there():
    """The README: the pitch, the two commands first, what a dataset holds, the commands, a paragraph each for the
    model and studies, and a link to every page of docs/; each link of every page leads to a file that is there;
    figures say what hardware they came from, not "this machine"."""
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) < 150
    blocks = re.findall(r"```bash\n(.*?)```", readme, re.S)
    assert "clearstereo render --preset room" in blocks[0] and "clearstereo preview" in blocks[0] and blocks[1].strip() == "bash .ci/run"
    linked = set(re.findall(r"\]\((docs/[\w-]+\.md)\)", readme))
    assert linked == {p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").glob("*.md")}
    for page in DOC_PAGES:
        for target in re.findall(r"\]\(([^)#\s]+)\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), (page.name, target)
    for phrase in ("this 2-core", "this machine", "this CPU", "here)"):
        assert phrase not in readme, phrase
