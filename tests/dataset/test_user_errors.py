"""A corpus of bad inputs across every subcommand: each gives exit 2, one line naming the culprit, no traceback,
and leaves everything written before exactly as it was."""

import hashlib
import os
import shlex
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, evaluate_cli, train_cli
from PIL import Image

TINY_TRAIN = ROOT / "configs" / "tiny.yaml"
TINY_STUDY = ROOT / "configs" / "study_tiny.yaml"


def snapshot(*roots):
    """Every file under `roots` with its bytes' digest and mtime."""
    out = {}
    for root in roots:
        for p in sorted(root.rglob("*")) if root.exists() else []:
            if p.is_file():
                out[str(p)] = (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            else:
                out[str(p)] = "dir"
    return out


@pytest.fixture(scope="module")
def world(tiny_dataset, tmp_path_factory):
    """Files the bad commands point at: a dataset, a finished run, a checkpoint, images, junk."""
    import torch

    from clearstereo.model.checkpoint import save_model
    from clearstereo.model.config import ModelConfig
    from clearstereo.model.stereo import StereoModel

    w = tmp_path_factory.mktemp("world")
    ds = w / "ds"
    shutil.copytree(tiny_dataset, ds)
    (w / "file.txt").write_text("not a folder\n")
    (w / "junk.yaml").write_text("scene: [unclosed\n")
    (w / "unknown.yaml").write_text("preset: tiny\nscenes: 3\n")
    (w / "empty_meshes").mkdir()
    (w / "junk_meshes").mkdir()
    (w / "junk_meshes" / "broken.obj").write_text("this is not a mesh\n")
    (w / "badlib.yaml").write_text("shiny: {kind: unobtainium}\n")
    (w / "milkylib.yaml").write_text("chalk: {kind: diffuse, medium: {density: 500}}\nfoggy: {kind: dielectric, medium: {density: -1}}\n")
    (w / "roughlib.yaml").write_text("felt: {kind: diffuse, roughness_map: {kinds: [smudged]}}\n")
    (w / "filmlib.yaml").write_text("pane: {kind: dielectric, alpha: [0.2, 0.4]}\n")
    (w / "notasample").mkdir()
    (w / "badscene").mkdir()
    (w / "badscene" / "scene.json").write_text("{ not json")
    torch.manual_seed(0)
    save_model(StereoModel(ModelConfig(mono_encoder=None, hidden_dims=(32, 32, 32))), w / "m.pth")
    rng = np.random.default_rng(0)
    for name, size in (("a.png", (32, 64)), ("b.png", (32, 60))):
        Image.fromarray(rng.integers(0, 255, (*size, 3), dtype=np.uint8)).save(w / name)
    shutil.copy(w / "a.png", w / "a2.png")  # a right view that is another file (the same file twice is refused)
    (w / "lefts").mkdir()
    (w / "rights").mkdir()
    for k in range(2):
        shutil.copy(w / "a.png", w / "lefts" / f"{k}.png")
    shutil.copy(w / "a.png", w / "rights" / "0.png")
    run = w / "run"
    res = train_cli(ds, run, cwd=w)
    assert res.returncode == 0, res.stderr[-2000:]
    (w / "emptyrun").mkdir()
    (w / "badfield.yaml").write_text("preset: room\nscene:\n  lights:\n    lamps: many\n")
    assert evaluate_cli(run / "checkpoints" / "model_0000001.pth", ds, run / "r.json", w / "preds").returncode == 0
    shutil.rmtree(w / "preds")
    (w / "dupkeys.yaml").write_text("preset: tiny\nspp: 0\nspp: 4\n")
    (w / "dupkeys_train.yaml").write_text("lr: 0.1\nsteps: 2\nlr: 0.2\n")
    (w / "dupkeys_study.yaml").write_text("seeds: [0]\nseeds: [1]\n")
    (w / "mislib.yaml").write_text("mine: {kind: dielectric, roughnes: 0.1}\n")
    (w / "mono.yaml").write_text("model: {mono_encoder: vitz}\n")
    (w / "typo_study.yaml").write_text(
        "train: TRAIN\nbudget: {steps: 1, crop: [32, 64], batch_size: 1}\ndata:\n  opaque: {path: ds}\n  heldout: {path: ds}\n"
        "arms:\n  - {name: control, data: [clearstereo=opaque]}\n  - {name: glass, data: [clearstereo=opaqe]}\ncontrol: control\nevaluate: [clearstereo=heldout]\n".replace(
            "TRAIN", str(TINY_TRAIN)
        )
    )
    (w / "notastudy").mkdir()
    (w / "notastudy" / "thesis.tex").write_text("mine\n")
    (w / "dup").mkdir()  # two left images whose outputs would share one name (x.pfm)
    shutil.copy(w / "a.png", w / "dup" / "x.png")
    Image.open(w / "a.png").save(w / "dup" / "x.jpg")
    return w


# (subcommand and arguments with {w} for the world folder, text the one line must contain)
CASES = [
    # render
    ("render --preset bogus --out {w}/o", "unknown preset 'bogus'"),
    ("render --config {w}/missing.yaml --out {w}/o", "missing.yaml: cannot read"),
    ("render --config {w}/junk.yaml --out {w}/o", "junk.yaml: not valid"),
    ("render --config {w}/unknown.yaml --out {w}/o", "unknown field 'scenes'"),
    ("render --preset tiny --out {w}/o --set scene.width=wide", "--set scene.width=wide: expected an integer"),
    ("render --preset tiny --out {w}/o --set scene.width", "expected KEY=VALUE (e.g. --set scene.camera.baseline"),
    ("render --preset tiny --out {w}/o --set scene.materials.glass='{milky: 1}'", "scene.materials.glass.milky: no such material template"),
    (
        "render --preset tiny --out {w}/o --set scene.materials.glass='{clear_glass: 0}'",
        "scene.materials.glass: at least one weight must be > 0",
    ),
    ("render --preset tiny --out {w}/o --set scene.materials.clutter='{matte: -1}'", "scene.materials.clutter.matte: weight must be >= 0"),
    ("render --preset tiny --out {w}/o --set scene.objects.families='{mesh: 1}'", "mesh_dir: required"),
    (
        "render --preset tiny --out {w}/o --set scene.objects.families='{mesh: 1}' --set scene.objects.mesh_dir={w}/nothing",
        "is not a folder",
    ),
    (
        "render --preset tiny --out {w}/o --set scene.objects.families='{mesh: 1}' --set scene.objects.mesh_dir={w}/empty_meshes",
        "no .obj/.ply/.glb/.gltf/.stl/.off files",
    ),
    (
        "render --preset tiny --out {w}/o --set scene.objects.families='{mesh: 1}' --set scene.objects.mesh_dir={w}/junk_meshes",
        "broken.obj",
    ),
    ("render --preset tiny --out {w}/o --set scene.materials.library=[{w}/badlib.yaml]", "badlib.yaml: shiny"),
    ("render --preset tiny --out {w}/o --set scene.materials.library=[{w}/milkylib.yaml]", "chalk: medium: only a dielectric"),
    ("render --preset tiny --out {w}/o --set scene.materials.library=[{w}/filmlib.yaml]", "pane: alpha: a dielectric is drawn whole"),
    (
        "render --preset tiny --out {w}/o --set scene.materials.library=[{w}/roughlib.yaml]",
        "felt: roughness_map: only metals and dielectrics",
    ),
    ("render --preset room --out {w}/o --set scene.lights.sun=2", "lights.sun: expected a probability in 0..1"),
    (
        "render --preset room --out {w}/o --set scene.lights.key_radius=[0.05,0.9]",
        "lights.key_radius: expected a radius in metres of at most 0.5",
    ),
    ("render --preset room --out {w}/o --set scene.lights.lamp_radius=[0,0.05]", "lights.lamp_radius: expected positive values"),
    (
        "render --preset room --out {w}/o --set scene.lights.temperature_k=[500,3000]",
        "lights.temperature_k: expected kelvin in 1000..40000",
    ),
    ("render --preset room --out {w}/o --set scene.lights.lamps=[3,1]", "lights.lamps: expected 0 <= lo <= hi"),
    ("render --preset room --out {w}/o --set scene.objects.glass_door_prob=2", "objects.glass_door_prob: expected a probability in 0..1"),
    ("render --preset tiny --out {w}/o --variant bogus", "--variant 'bogus': not supported"),
    ("render --preset tiny --out {w}/o --variant scalar_spectral", "--variant 'scalar_spectral': not supported"),
    ("render --preset tiny --out {w}/o --variant cuda_ad_rgb", "no CUDA device"),
    ("render --preset tiny --out {w}/o --set denoise=true --backend blender --set variant=x", "'blender' does not take option 'variant'"),
    ("render --preset tiny --out {w}/o --adaptive", "'mitsuba' does not take option 'adaptive'"),
    ("render --preset tiny --out {w}/o --threads 1", "'mitsuba' does not take option 'threads'"),
    ("render --preset tiny --out {w}/o --device optix", "'mitsuba' does not take option 'device'"),
    ("render --preset tiny --out {w}/o --backend povray", "--backend povray: expected one of 'mitsuba', 'blender'"),
    ("render --preset tiny --out {w}/o --shard 4/4", "--shard '4/4'"),
    ("render --preset tiny --out {w}/o --shard half", "--shard 'half'"),
    ("render --preset tiny --out {w}/o --workers 0", "--workers: expected >= 1"),
    ("render --preset tiny --out {w}/o --spp 0", "--spp 0: expected >= 1"),
    ("render --preset tiny --out {w}/o --num-scenes -1", "--num-scenes -1: expected >= 1"),
    ("render --preset tiny --out {w}/o --num-scenes 0", "--num-scenes 0: expected >= 1 sample"),
    ("render --preset tiny --out {w}/o --set spp=4 --spp 8", "--spp 8 and --set spp=4 disagree"),
    ("render --preset tiny --out {w}/file.txt", "exists and is not a folder"),
    ("render --preset tiny --out {w}/file.txt/sub", "cannot write there"),
    (
        "render --preset tiny --out {w}/ds --num-scenes 4 --seed 8 --spp 8",
        "another config (differs in: seed; seed: 7 in the dataset, 8 now); pass --seed 7 to go on",
    ),
    ("render --preset tiny --config {w}/unknown.yaml --out {w}/o", "either --preset or --config"),
    # preview, check, export-blend
    ("preview {w}/notasample", "not a clearstereo dataset"),
    ("preview {w}/ds --max-samples -1", "--max-samples: expected >= 1"),
    ("preview {w}/ds --out {w}/notasample", "is a folder"),
    ("preview {w}/ds --out {w}/file.txt/p.png", "cannot write there"),
    ("check {w}/nothing", "no such directory"),
    ("check {w}/notasample --repair", "not a clearstereo dataset"),
    ("export-blend {w}/notasample {w}/x.blend", "not a sample folder"),
    ("export-blend {w}/ds/scenes/000000 {w}/x.obj", "expected a .blend"),
    ("export-blend {w}/badscene {w}/x.blend", "scene.json: not valid JSON"),
    # train
    ("train --config TINY --data clearstereo={w}/ds --out {w}/file.txt", "exists and is not a folder"),
    ("train --config TINY --data clearstereo={w}/ds --out {w}/run", "holds a run"),
    ("train --config TINY --data clearstereo={w}/ds --out {w}/emptyrun --resume", "nothing to resume"),
    ("train --config TINY --data clearstereo={w}/ds --out {w}/run --resume --overwrite", "either --resume or --overwrite"),
    ("train --config TINY --data clearstereo --out {w}/o", "expected KIND=PATH"),
    (
        "train --config TINY --data clearstereo={w}/ds --out {w}/o --set checkpoint_updates=some",
        "expected 'none', 'convolutions', 'all' or true/false",
    ),
    ("render --preset room --out {w}/o --set scene.room.wall_mirror_prob=2", "room.wall_mirror_prob: expected a probability"),
    ("train --config TINY --data booster={w}/nothing --out {w}/o", "no such folder"),
    ("train --config TINY --data clearstereo={w}/ds --set stage=warp --out {w}/o", "--set stage=warp: expected one of"),
    ("train --config TINY --data clearstereo={w}/ds --set lr=fast --out {w}/o", "--set lr=fast: expected a number"),
    ("train --config TINY --data clearstereo={w}/ds --set lr --out {w}/o", "e.g. --set lr=1e-4"),
    ("train --config TINY --data clearstereo={w}/ds --set steps=3 --steps 5 --out {w}/o", "--steps 5 and --set steps=3 disagree"),
    ("train --config {w}/missing.yaml --out {w}/o", "missing.yaml: cannot read"),
    ("train --config TINY --data clearstereo={w}/ds --init {w}/missing.pth --out {w}/o", "no such checkpoint file"),
    ("train --out {w}/o", "give --config"),
    # evaluate
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds --out {w}/notasample", "is a folder"),
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds --out {w}/file.txt/r.json", "cannot write there"),
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds --save-predictions {w}/file.txt", "exists and is not a folder"),
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds --limit 0", "--limit: expected >= 1"),
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds --iters 0", "--iters: expected >= 1"),
    ("evaluate --checkpoint {w}/m.pth --dataset flickr={w}/ds", "dataset 'flickr': unknown"),
    ("evaluate --checkpoint {w}/missing.pth --dataset clearstereo={w}/ds", "no such checkpoint file"),
    ("evaluate --checkpoint {w}/file.txt --dataset clearstereo={w}/ds", "a text file, not a PyTorch checkpoint"),
    # predict
    ("predict --checkpoint {w}/m.pth --left {w}/nothing.png --right {w}/a.png --out {w}/d.pfm", "--left"),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/b.png --out {w}/d.pfm", "a pair must have one size"),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a2.png --out {w}/d.pfm --iters 0", "--iters: expected >= 1"),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a2.png --out {w}/d.pfm --device cuda", "no CUDA device"),
    ("predict --checkpoint {w}/m.pth --left {w}/lefts --right {w}/rights --out {w}/preds", "--left gives 2 images and --right 1"),
    ("predict --checkpoint {w}/m.pth --left {w}/lefts --right {w}/lefts --out {w}/d.pfm", "need an output folder"),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a.png --out {w}/file.txt/d.pfm", "cannot write there"),
    ("predict --checkpoint {w}/file.txt --left {w}/a.png --right {w}/a2.png --out {w}/d.pfm", "a text file, not a PyTorch checkpoint"),
    # what a new user hit (issue 17)
    ("render --preset tiny --out {w}/o --seed -1", "--seed -1: expected an integer >= 0"),
    ("render --preset tiny --out {w}/o --set seed=-5", "--set seed=-5: expected an integer >= 0"),
    ("train --config TINY --data clearstereo={w}/ds --seed -1 --out {w}/o", "--seed -1: expected an integer >= 0"),
    ("render --preset tiny --out {w}/o --width 32000 --height 18000", "--width 32000 --height 18000: one sample needs about"),
    ("render --preset tiny --out {w}/o --width 0", "--width 0: expected at least 8 pixels"),
    ("render --preset room --out {w}/o --rr-depth 0", "--rr-depth 0: expected >= 1, got 0"),
    ("render --preset room --out {w}/o --set scene.camera.fill=[0.5,2]", "camera.fill: expected shares in (0, 1]"),
    ("render --preset room --out {w}/o --set scene.camera.pitch_deg=[10,95]", "camera.pitch_deg: expected -89..89 degrees"),
    ("render --preset room --out {w}/o --set scene.objects.cluster_radius=[-1,1]", "objects.cluster_radius: expected positive"),
    ("render --preset room --out {w}/o --set scene.objects.layered_prob=2", "objects.layered_prob: expected a probability"),
    ("render --preset tiny --out {w}/lefts", "holds files that are not a clearstereo dataset (0.png, 1.png)"),
    ("render --config {w}/badfield.yaml --out {w}/o", "badfield.yaml: scene.lights.lamps"),
    ("render --preset tiny --num-scene 3 --out {w}/o", "unrecognized arguments: --num-scene 3; did you mean --num-scenes for --num-scene?"),
    # what a new user hit (issue 30)
    ("render --preset tiny --num-scene 3", "render: unrecognized arguments: --num-scene; did you mean --num-scenes"),
    ("train --config TINY --data clearstereo={w}/ds --set lrr=0.1 --out {w}/o", "--set lrr=0.1: unknown field 'lrr' (did you mean 'lr'?"),
    ("train --config TINY --data clearstereo={w}/ds --val clearstereo={w}/ds:0.5 --out {w}/o", "a held-out set takes no weight"),
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds:0.5", "a held-out set takes no weight"),
    ("preview {w}/ds --out {w}/p.gif", "expected a .png or .jpg file name"),
    ("study {w}/missing.yaml --out {w}/o", "missing.yaml: cannot read"),
    ("render --preset tiny --set scene.world.blend=nothere.blend --out {w}/o", "scene.world.blend: only the blend layout reads"),
    ("render --preset tiny --set scene.objects.mesh_dir={w} --out {w}/o", "scene.objects.mesh_dir: no family reads it"),
    ("render --preset tiny --bogus", "unrecognized arguments: --bogus"),
    ("check {w}/notasample", "not a clearstereo dataset"),
    ("compare {w}/run/r.json --metric foo", "--metric foo: not in these results"),
    ("compare {w}/run/r.json --regions nowhere", "--regions nowhere: matches no region"),
    ("compare {w}/a.png", "a PNG image, not a JSON file"),
    ("compare {w}/missing.json", "missing.json: cannot read"),
    ("train --config TINY --data clearstereo={w}/ds --init {w}/a.png --out {w}/o", "a PNG image, not a PyTorch checkpoint"),
    (
        "train --config TINY --data clearstereo={w}/ds --init {w}/m.pth --out {w}/o",
        "a RAFT-Stereo checkpoint, the config asks for fused vits",
    ),
    ("evaluate --checkpoint {w}/a.png --dataset clearstereo={w}/ds", "a PNG image, not a PyTorch checkpoint"),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a.png --out {w}/a_disp.png", "the disparity of one pair is a .pfm file"),
    ("predict --checkpoint {w}/m.pth --left {w}/dup --right {w}/dup --out {w}/preds", "would both be written as"),
    # what a new user hit, part three (issue 45)
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a.png --out {w}/d.pfm", "--left and --right both give"),
    (
        "predict --checkpoint {w}/m.pth --left {w}/ds/scenes/000000/class_left.png --right {w}/a.png --out {w}/d.pfm",
        "is a label map of a clearstereo sample",
    ),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a2.png --out {w}/d.pfm --png {w}/x.jpg", "give a name ending in .png"),
    ("predict --checkpoint {w}/m.pth --left {w}/a.png --right {w}/a2.png --out {w}/d.pfm --range 5,1", "--range '5,1': expected LO < HI"),
    ("evaluate --checkpoint {w}/m.pth --dataset clearstereo={w}/ds --out {w}/x.txt", "give a name ending in .json"),
    (
        "study {w}/typo_study.yaml --out {w}/st",
        "opaqe is not a data set of this study (opaque, heldout) nor a folder; did you mean opaque?",
    ),
    ("study {w}/dupkeys_study.yaml --out {w}/st", "key 'seeds' given twice in one mapping (lines 1 and 2)"),
    (f"study {TINY_STUDY} --out {{w}}/ds", "is a clearstereo dataset, not a study's folder"),
    (f"study {TINY_STUDY} --out {{w}}/notastudy", "holds files that are not a study's (thesis.tex)"),
    (f"study {TINY_STUDY} --out {{w}}/st --wait-timeout 0", "--wait-timeout 0: expected seconds > 0"),
    ("compare {w}/run/r.json --regions All", "--regions All: matches no region; did you mean first/All"),
    ("compare {w}/run/r.json --regions 'frist/*'", "did you mean first/*"),
    ("render --preset tiny --out {w}/ds --num-scenes 4 --seed 7 --spp 4", "spp: 8 in the dataset, 4 now); pass --spp 8 to go on with it"),
    (
        "render --preset tiny --out {w}/ds --num-scenes 4 --seed 7 --spp 8 --width 32",
        "scene.width: 64 in the dataset, 32 now); pass --width 64",
    ),
    ("render --preset tabletop --out {w}/ds --num-scenes 4", "it was made with --preset tiny, this run uses tabletop"),
    ("train --config TINY --data clearstereo={w}/ds:abc --out {w}/o", "the text after ':' is the weight, a number > 0 (got 'abc')"),
    ("render --config {w}/dupkeys.yaml --out {w}/o", "dupkeys.yaml: key 'spp' given twice in one mapping (lines 2 and 3)"),
    ("train --config {w}/dupkeys_train.yaml --data clearstereo={w}/ds --out {w}/o", "key 'lr' given twice"),
    ("render --preset tiny --out {w}/o --verbose", "--verbose goes before the subcommand: clearstereo --verbose render"),
    (
        "render --preset tiny --out {w}/o --set scene.materials.library=[{w}/mislib.yaml]",
        "unknown field 'roughnes'; did you mean 'roughness'?",
    ),
    (
        "render --preset tiny --out {w}/o --set scene.materials.glass='{clear_glas: 1}'",
        "no such material template (did you mean clear_glass?",
    ),
    ("render --preset tiny --out {w}/o --set spp=0", "--set spp=0: expected >= 1 samples per pixel, got 0"),
    ("render --preset tiny --out {w}/o --set max_depth=0", "--set max_depth=0: expected >= 1 light-path bounces, got 0"),
    ("train --config {w}/mono.yaml --data clearstereo={w}/ds --out {w}/o", "expected one of 'vitl', 'vitb', 'vits' or null, got 'vitz'"),
    ("preview {w}/ds --illumination 2", "--illumination 2: "),
]


def run(command: str, w):
    args = [a.replace("{w}", str(w)) for a in shlex.split(command)]
    args = [str(TINY_TRAIN) if a == "TINY" else a for a in args]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, "-m", "clearstereo", *args], cwd=w, capture_output=True, text=True, env=env, timeout=300)


def _main_in_a_fresh_process(args: list[str], cwd: str) -> tuple[int, str]:
    """`clearstereo ARGS` as the console script runs it, in a process of its own forked from a server that has
    already imported clearstereo and torch (the interpreter's start-up and torch's import, 2-3 s a command, are
    what the corpus would otherwise spend its time on); its exit code and what it wrote to stderr."""
    import tempfile
    import traceback

    os.chdir(cwd)
    with tempfile.TemporaryFile("w+") as err:
        os.dup2(err.fileno(), 2)
        sys.stderr = open(2, "w", closefd=False)
        try:
            from clearstereo.cli import main

            rc = main(args)
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 1
        except BaseException:
            traceback.print_exc()
            rc = 1
        sys.stderr.flush()
        err.seek(0)
        return rc, err.read()


def test_every_bad_input_is_one_line_exit_2_and_changes_nothing(world):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from types import SimpleNamespace

    assert len(CASES) >= 40
    before = snapshot(world)
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["torch", "clearstereo.cli", "clearstereo.dataset.generate", "clearstereo.training.trainer"])
    argv = [[str(TINY_TRAIN) if a == "TINY" else a.replace("{w}", str(world)) for a in shlex.split(c)] for c, _ in CASES]
    with ProcessPoolExecutor(2, mp_context=ctx, max_tasks_per_child=1) as pool:  # a fresh process a command
        done = list(pool.map(_main_in_a_fresh_process, argv, [str(world)] * len(argv)))
    results = [SimpleNamespace(returncode=rc, stderr=err) for rc, err in done]
    failures = []
    for (command, expected), res in zip(CASES, results):
        print(f"{command}\n    -> {res.stderr.strip()}")  # the corpus with its messages, shown with pytest -s
        lines = res.stderr.strip().splitlines()
        ok = res.returncode == 2 and len(lines) == 1 and lines[0].startswith("clearstereo: error: ") and expected in lines[0]
        if not ok or "Traceback" in res.stderr:
            failures.append(f"{command}\n  rc={res.returncode} stderr={res.stderr.strip()[-600:]!r}")
    assert not failures, "\n".join(failures)
    assert snapshot(world) == before, "a failed command changed files"


@pytest.mark.parametrize("command", ["train --config TINY --out {w}/o", "predict --checkpoint x --left x --right x --out x"])
def test_commands_that_need_torch_say_how_to_get_it(command, world):
    argv = [str(TINY_TRAIN) if a == "TINY" else a.replace("{w}", str(world)) for a in command.split()]
    code = f"import sys; sys.modules['torch'] = None; from clearstereo.cli import main; sys.exit(main({argv!r}))"
    res = subprocess.run([sys.executable, "-c", code], cwd=world, capture_output=True, text=True)
    assert res.returncode == 2 and "PyTorch is not installed" in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_blender_gpu_device_that_is_not_there(world):
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    before = snapshot(world)
    res = run("render --preset tiny --backend blender --device cuda --out {w}/o", world)
    assert res.returncode == 2 and "--device cuda: Cycles finds no CUDA device" in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert snapshot(world) == before
