import os
import shutil
import subprocess
import sys
from pathlib import Path

if os.environ.get("PYTEST_XDIST_WORKER"):
    # Two test processes on two cores (.ci/run): one OpenMP thread each for torch's kernels, in this process and in
    # the commands it starts. Two processes of two spinning OpenMP threads on two cores ran torch tests 3-4x slower.
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest

from clearstereo.materials.spec import Material
from clearstereo.scenes.description.scene import Environment, Scene, SceneObject, StereoRig, trs

ROOT = Path(__file__).resolve().parents[1]
DOC_PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]  # the front door, then docs/


def docs_text() -> str:
    """Every documentation page's text, the README first."""
    return "\n".join(p.read_text() for p in DOC_PAGES)


REF = ROOT / "tests" / "reference" / "fused-model"  # official outputs, copied from shared/ (see its README)


def load_reference_module(name: str):
    """A helper script of the reference data (init_rule, make_inputs), imported by path."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"reference_{name}", REF / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rig(width=64, height=48, f=50.0, baseline=0.1, cx=None, cy=None, pose=None, fy=None):
    kw = {} if pose is None else {"pose": pose}
    return StereoRig(
        width=width,
        height=height,
        fx=f,
        fy=fy or f,
        cx=width / 2 if cx is None else cx,
        cy=height / 2 if cy is None else cy,
        baseline=baseline,
        **kw,
    )


def facing_camera(z, x=0.0, y=0.0):
    """Transform placing a quad (normal +z) at camera-frame depth z, facing the identity-pose camera."""
    flip = np.diag([1.0, -1.0, -1.0])
    return trs((x, y, z), flip)


MATTE = Material(kind="diffuse", color=(0.7, 0.7, 0.7))
GLASS = Material(kind="dielectric", ior=1.5)


def make_scene(objects, materials=None, r=None, env=None):
    """objects: list of (shape, material name, transform)."""
    materials = materials or {"matte": MATTE, "glass": GLASS}
    objs = [SceneObject(name=f"o{k}", shape=s, material=m, transform=t) for k, (s, m, t) in enumerate(objects)]
    return Scene(rig=r or rig(), objects=objs, materials=materials, environment=env or Environment())


def run_cli(*args, timeout=600, cwd=ROOT, env=None, **kw):
    """`clearstereo ARGS` in a process of its own (env: variables added to this one's)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "clearstereo", *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env, **kw
    )


def kill_cli_when(target: Path, *args, timeout=400) -> str:
    """`clearstereo ARGS` killed (SIGKILL) as soon as `target` exists (or the command ends); its output."""
    import signal
    import time

    proc = subprocess.Popen(
        [sys.executable, "-m", "clearstereo", *map(str, args)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    deadline = time.time() + timeout
    while not target.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return proc.stdout.read()


def train_args(dataset, out, *extra, steps=1) -> list[str]:
    """The arguments of `clearstereo train` with the tiny recipe on a clearstereo dataset."""
    return [
        "train",
        "--config",
        str(ROOT / "configs" / "tiny.yaml"),
        "--data",
        f"clearstereo={dataset}",
        "--steps",
        str(steps),
        "--out",
        str(out),
        "--quiet",
        *map(str, extra),
    ]


def train_cli(dataset, out, *extra, steps=1, cwd=ROOT):
    return run_cli(*train_args(dataset, out, *extra, steps=steps), cwd=cwd)


def evaluate_cli(checkpoint, dataset, results, predictions, *extra):
    """`clearstereo evaluate` of a checkpoint on a clearstereo dataset, 2 iterations, results and maps saved."""
    return run_cli(
        "evaluate",
        "--checkpoint",
        checkpoint,
        "--dataset",
        f"clearstereo={dataset}",
        "--iters",
        2,
        "--out",
        results,
        "--save-predictions",
        predictions,
        "--quiet",
        *extra,
    )


TINY_TRAIN = {  # a study's training config that runs a step in a second (tests/study/)
    "model": {"mono_encoder": None, "hidden_dims": [16, 16, 16], "n_gru_layers": 1},
    "augment": {"min_scale": 0.0, "max_scale": 0.0, "stretch_prob": 0.0, "eraser_prob": 0.0, "asymmetric_prob": 0.0, "yjitter": False},
    "num_workers": 0,
    "threads": 2,
    "image_every": 1000,
    "checkpoint_every": 1,
}


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """A real tiny dataset rendered once for the session (Mitsuba, few spp)."""
    out = tmp_path_factory.mktemp("tiny") / "ds"
    res = run_cli("render", "--preset", "tiny", "--out", out, "--num-scenes", 4, "--seed", 7, "--spp", 8, "--quiet")
    assert res.returncode == 0, res.stderr
    return out


def small_model(path):
    """A small RAFT-Stereo checkpoint (random weights, seed 0) at `path`, for commands that need one."""
    import torch

    from clearstereo.model.checkpoint import save_model
    from clearstereo.model.config import ModelConfig
    from clearstereo.model.stereo import StereoModel

    torch.manual_seed(0)
    save_model(StereoModel(ModelConfig(mono_encoder=None, hidden_dims=(32, 32, 32))), path)
    return path


def tumbler(fill):
    """The profiles of a straight glass 10 cm tall, 3 cm in radius, filled to `fill` metres (None: empty)."""
    from clearstereo.scenes.samplers.vessels import vessel_parts

    return vessel_parts([0.0, 0.05, 0.1], [0.03, 0.03, 0.03], 0.003, 0.01, fill)


def loft_scene():
    """A backdrop, a square bottle (superellipse, round neck), a twisted hexagonal vase and a dimpled mug in glass,
    seen from the front: the shapes of scenes.samplers.shaped for the backends' depth tests."""
    from clearstereo.scenes.description.scene import Shape
    from clearstereo.scenes.samplers import shaped

    r = rig(width=64, height=48, f=60.0, baseline=0.1, cx=31.3, cy=22.8)
    rng = np.random.default_rng(1)
    up = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # a part's z (up) along the camera's -y
    objects = [(Shape("quad", {"size": [5.0, 5.0]}), "matte", facing_camera(1.2))]
    for x, sampler in ((-0.12, shaped._square_bottle), (0.0, shaped._twisted_vase), (0.12, shaped._dimpled_mug)):
        parts = sampler(rng, 0.0, 0.0)
        objects += [(p.shape, "glass", trs((x, 0.08, 0.6), up)) for p in parts]
    return make_scene(objects, r=r)


def moved_and_repaired(out, tmp_path, source):
    """Dataset `out` moved to another folder, the user's folder it was made from (`source`) deleted, one
    sample's disparity corrupted, and `check --repair` run on it (which must repair that one): the new folder."""
    moved = tmp_path / "elsewhere" / "ds"
    shutil.move(out, moved)
    shutil.rmtree(source)
    (moved / "scenes" / "000001" / "disp_left.pfm").write_bytes(b"junk")
    res = run_cli("check", moved, "--repair")
    assert res.returncode == 0 and "repaired 1 samples" in res.stdout, res.stdout + res.stderr
    return moved


# The longest files first: CI's two processes take whole files in this order (--dist loadfile), so the long ones
# start at once and the short ones fill in around them, instead of one long file running alone at the end.
LONGEST_FIRST = (
    "training/test_training.py",
    "model/test_model.py",
    "study/test_study.py",
    "dataset/test_reliability.py",
    "scenes/test_room.py",
    "dataset/test_user_errors.py",
)


def pytest_collection_modifyitems(items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(Path(item.fspath).relative_to(ROOT / "tests").as_posix(), len(rank)))
