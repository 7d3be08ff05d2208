"""The dataset command end to end with real renders: check, determinism, resume after a kill, shards, errors."""

import ast
import hashlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, run_cli

from clearstereo.dataset.check import check_sample
from clearstereo.fileio import read_pfm, write_pfm
from clearstereo.sample_format import GT_FILES, SAMPLE_FILES

TINY = ["--preset", "tiny", "--spp", "4", "--quiet"]


def digest(folder: Path, names) -> dict:
    return {n: hashlib.sha256((folder / n).read_bytes()).hexdigest() for n in names}


def test_tiny_dataset_passes_check_and_has_exact_layout(tiny_dataset):
    res = run_cli("check", tiny_dataset)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "4 of 4 samples good" in res.stdout
    for folder in sorted((tiny_dataset / "scenes").iterdir()):
        assert sorted(p.name for p in folder.iterdir()) == sorted(SAMPLE_FILES)
    import json

    m = json.loads((tiny_dataset / "manifest.json").read_text())
    assert m["samples_present"] == 4 and m["config"]["seed"] == 7
    assert sum(m["material_classes"].values()) == sum(m["object_families"].values())
    meta = json.loads((tiny_dataset / "scenes" / "000000" / "meta.json").read_text())
    assert meta["seed_entropy"] == [7, 0] and meta["renderer"]["backend"] == "mitsuba" and meta["versions"]["mitsuba"]


def test_preview_writes_a_contact_sheet(tiny_dataset, tmp_path):
    from PIL import Image

    res = run_cli("preview", tiny_dataset, "--out", tmp_path / "p.png")
    assert res.returncode == 0, res.stderr
    img = Image.open(tmp_path / "p.png")
    assert img.width >= 6 * 64 and img.height > 4 * 48


def test_check_names_a_corrupted_sample(tiny_dataset, tmp_path):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(tiny_dataset, bad)
    folder = bad / "scenes" / "000002"
    d = read_pfm(folder / "disp_left.pfm")
    write_pfm(folder / "disp_left.pfm", d * 1.05)  # no longer fx * B / Z
    (bad / "scenes" / "000003" / "occ_left.png").unlink()
    res = run_cli("check", bad)
    assert res.returncode == 1
    assert "BAD 000002: disp_left != fx * baseline / depth_left" in res.stdout
    assert "BAD 000003: missing occ_left.png" in res.stdout
    assert "000001" not in res.stdout


def test_check_catches_a_wrong_warp(tiny_dataset, tmp_path):
    import shutil

    from clearstereo.fileio import read_png, write_png

    bad = tmp_path / "shifted"
    shutil.copytree(tiny_dataset / "scenes" / "000000", bad)
    right = read_png(bad / "right.png")
    write_png(bad / "right.png", np.ascontiguousarray(np.roll(right, 2, axis=1)))
    assert any("photometric" in p for p in check_sample(bad))


def test_same_seed_gives_identical_scene_and_ground_truth(tiny_dataset, tmp_path):
    out = tmp_path / "again"
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 2, "--seed", 7, "--spp", 8)
    assert res.returncode == 0, res.stderr
    for name in ("000000", "000001"):
        assert digest(out / "scenes" / name, ("scene.json", *GT_FILES)) == digest(tiny_dataset / "scenes" / name, ("scene.json", *GT_FILES))
    other = tmp_path / "other"
    assert run_cli("render", *TINY, "--out", other, "--num-scenes", 1, "--seed", 8).returncode == 0
    assert (other / "scenes/000000/scene.json").read_bytes() != (out / "scenes/000000/scene.json").read_bytes()


def test_generator_code_has_no_global_rng_or_clock():
    banned_calls = {
        "time",
        "perf_counter",
        "now",
        "today",
        "uuid1",
        "uuid4",
        "seed",
        "rand",
        "randn",
        "randint",
        "random",
        "choice",
        "shuffle",
        "uniform",
        "normal",
        "default_rng",
    }
    for pkg in ("scenes", "materials", "groundtruth"):
        for path in (ROOT / pkg).glob("*.py"):
            tree = ast.parse(path.read_text())
            for node in ast.walk(tree):
                if isinstance(node, ast.Import) or isinstance(node, ast.ImportFrom):
                    names = [a.name for a in node.names] + [getattr(node, "module", "") or ""]
                    assert not {"random", "uuid", "time", "datetime"} & set(names), f"{path.name} imports {names}"
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and isinstance(node.func.value, ast.Attribute):
                    # np.random.<fn>(...) uses the global RNG, except default_rng(seed) with an explicit seed
                    if node.func.value.attr == "random" and node.func.attr in banned_calls:
                        assert node.func.attr == "default_rng" and node.args, (
                            f"{path.name}:{node.lineno} global RNG np.random.{node.func.attr}"
                        )


def test_resume_after_kill_renders_each_sample_once(tmp_path):
    out = tmp_path / "ds"
    cmd = [sys.executable, "-m", "clearstereo", "render", *TINY, "--out", str(out), "--num-scenes", "8", "--seed", "3"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "scenes").glob("0*"))) < 2:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = {p.name: (p / "scene.json").stat().st_mtime_ns for p in (out / "scenes").glob("0*")}
    assert 2 <= len(done_before) < 8, "the kill should land mid-dataset"
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 8, "--seed", 3)
    assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in (out / "scenes").iterdir())
    assert names == [f"{i:06d}" for i in range(8)]  # no temp folder left, none missing, none twice
    for name, mtime in done_before.items():  # finished samples were skipped, not redone
        assert (out / "scenes" / name / "scene.json").stat().st_mtime_ns == mtime
    assert run_cli("check", out).returncode == 0


def test_shards_cover_the_dataset_exactly_once(tiny_dataset, tmp_path):
    out = tmp_path / "sharded"
    for spec in ("0/2", "1/2"):
        res = run_cli("render", *TINY, "--out", out, "--num-scenes", 4, "--seed", 7, "--spp", 8, "--shard", spec)
        assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in (out / "scenes").iterdir())
    assert names == [f"{i:06d}" for i in range(4)]
    for name in names:
        assert digest(out / "scenes" / name, GT_FILES) == digest(tiny_dataset / "scenes" / name, GT_FILES)


def test_slurm_arrays_with_any_step_and_offset_map_to_distinct_shards():
    from clearstereo.dataset.config import DatasetError
    from clearstereo.dataset.sharding import parse_shard

    def env(task, lo, hi, step, count):
        return {
            "SLURM_ARRAY_TASK_ID": str(task),
            "SLURM_ARRAY_TASK_MIN": str(lo),
            "SLURM_ARRAY_TASK_MAX": str(hi),
            "SLURM_ARRAY_TASK_STEP": str(step),
            "SLURM_ARRAY_TASK_COUNT": str(count),
        }

    for lo, hi, step in ((0, 6, 2), (4, 6, 1), (3, 15, 4), (0, 31, 1)):
        tasks = range(lo, hi + 1, step)
        shards = [parse_shard(None, env(t, lo, hi, step, len(tasks))) for t in tasks]
        assert sorted(i for i, _ in shards) == list(range(len(tasks))) and {n for _, n in shards} == {len(tasks)}
        covered = sorted(k for i, n in shards for k in range(i, 20, n))  # the samples the tasks render
        assert covered == list(range(20)), (lo, hi, step)
    assert parse_shard(None, {"SLURM_ARRAY_TASK_ID": "5", "SLURM_ARRAY_TASK_MIN": "4", "SLURM_ARRAY_TASK_COUNT": "3"}) == (1, 3)
    for bad in (env(5, 0, 6, 2, 4), env(8, 0, 6, 2, 4), env(1, 0, 7, 1, 3), {"SLURM_ARRAY_TASK_ID": "2"}):
        with pytest.raises(DatasetError):
            parse_shard(None, bad)
    assert parse_shard(None, {}) == (0, 1)
    assert parse_shard("2/5") == (2, 5)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--preset", "kitchen"], "unknown preset 'kitchen'"),
        (["--preset", "tiny", "--shard", "3/2"], "--shard '3/2': expected I/N"),
        (["--preset", "tiny", "--set", "scene.objects.count=[5, 2]"], "objects.count"),
        (["--preset", "tiny", "--set", "scene.camera.fov=3"], "unknown field 'fov'"),
        (["--config", "{bad_yaml}"], "not valid"),
        (["--config", "{missing_field}"], "scene.lights.area_radiance"),
        (["--preset", "tiny", "--out-is-a-file"], "cannot write there"),
    ],
)
def test_user_errors_exit_2_with_one_clear_line(tmp_path, args, message):
    (tmp_path / "bad.yaml").write_text("preset: tiny\nscene: {width: [64\n")
    (tmp_path / "missing.yaml").write_text("preset: tiny\nscene:\n  lights: {area_radiance: fast}\n")
    (tmp_path / "file").write_text("")
    out = tmp_path / "out"
    args = [a.replace("{bad_yaml}", str(tmp_path / "bad.yaml")).replace("{missing_field}", str(tmp_path / "missing.yaml")) for a in args]
    if "--out-is-a-file" in args:
        args.remove("--out-is-a-file")
        out = tmp_path / "file" / "sub"
    res = run_cli("render", *args, "--out", out, "--num-scenes", 1, "--quiet")
    assert res.returncode == 2, res.stdout + res.stderr
    assert message in res.stderr
    assert "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0


def test_resuming_with_another_config_is_refused(tiny_dataset):
    res = run_cli("render", *TINY, "--out", tiny_dataset, "--num-scenes", 4, "--seed", 99)
    assert res.returncode == 2 and "another config" in res.stderr
    same = ["--preset", "tiny", "--seed", 7, "--spp", 8, "--quiet"]  # as the fixture made it
    res = run_cli("render", *same, "--out", tiny_dataset, "--num-scenes", 4, "--set", "scene.objects.count=[1,2]")
    assert res.returncode == 2 and "(differs in: scene.objects.count;" in res.stderr  # the field, not just "scene"


def test_a_dataset_written_before_a_new_option_still_resumes(tiny_dataset, tmp_path):
    """A manifest without a section added since (scene.room) is read with that section's defaults."""
    import json
    import shutil

    out = tmp_path / "old"
    shutil.copytree(tiny_dataset, out)
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["config"]["scene"]["room"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    res = run_cli("render", "--preset", "tiny", "--seed", 7, "--spp", 8, "--quiet", "--out", out, "--num-scenes", 5)
    assert res.returncode == 0, res.stderr
    assert json.loads((out / "manifest.json").read_text())["samples_present"] == 5


def test_workers_and_overwrite_give_the_same_ground_truth(tiny_dataset, tmp_path):
    out = tmp_path / "par"
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 4, "--seed", 7, "--spp", 8, "--workers", 2)
    assert res.returncode == 0, res.stderr
    for name in ("000000", "000003"):
        assert digest(out / "scenes" / name, GT_FILES) == digest(tiny_dataset / "scenes" / name, GT_FILES)
    before = (out / "scenes/000001/meta.json").stat().st_mtime_ns
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 4, "--seed", 7, "--spp", 8, "--overwrite")
    assert res.returncode == 0, res.stderr
    assert (out / "scenes/000001/meta.json").stat().st_mtime_ns != before
    assert sorted(p.name for p in (out / "scenes").iterdir()) == [f"{i:06d}" for i in range(4)]


def test_user_mesh_directory(tmp_path):
    import trimesh

    meshes = tmp_path / "meshes"
    meshes.mkdir()
    trimesh.creation.icosphere(subdivisions=2).export(meshes / "ball.obj")
    trimesh.creation.box(extents=(1, 2, 3)).export(meshes / "brick.ply")
    out = tmp_path / "ds"
    res = run_cli(
        "render",
        *TINY,
        "--out",
        out,
        "--num-scenes",
        2,
        "--seed",
        1,
        "--set",
        "scene.objects.families={mesh: 1}",
        "--set",
        f"scene.objects.mesh_dir={meshes}",
        "--set",
        "scene.objects.count=[2,2]",
    )
    assert res.returncode == 0, res.stderr
    import json

    scene = json.loads((out / "scenes/000000/scene.json").read_text())
    files = [o["shape"]["params"]["path"] for o in scene["objects"] if o["shape"]["kind"] == "file"]
    # The meshes travel with the dataset: content-named copies under assets/, referred to relatively.
    assert files and all(f.startswith("../../assets/") and f.endswith(("-ball.obj", "-brick.ply")) for f in files)
    assert run_cli("check", out).returncode == 0
    # Move the dataset and delete the user's folder: the scenes still rebuild the same ground truth.
    import shutil

    from clearstereo import sample_format
    from clearstereo.groundtruth import compute_ground_truth
    from clearstereo.scenes.description.scene import load_scene

    moved = tmp_path / "elsewhere" / "ds"
    shutil.move(out, moved)
    shutil.rmtree(meshes)
    for folder in sample_format.sample_folders(moved):
        gt = compute_ground_truth(load_scene(folder / "scene.json"))
        assert np.array_equal(gt.disp_left, sample_format.read(folder, "disp_left"))
    assert run_cli("check", moved).returncode == 0


def test_missing_bpy_gives_the_install_command(tmp_path):
    """Simulate a machine without Blender's module: one line naming the pip command, exit 2."""
    code = (
        "import sys; sys.modules['bpy'] = None; from clearstereo.cli import main;"
        f"sys.exit(main(['render', '--preset', 'tiny', '--backend', 'blender', '--num-scenes', '1', '--out', r'{tmp_path / 'o'}', '--quiet']))"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2, res.stderr
    assert "pip install 'bpy==5.0.1'" in res.stderr and "Traceback" not in res.stderr
