"""A user's own package adds a family, a material template and a reader through entry points: docs/plugins.md's
package, file for file, installed with pip (a real pyproject.toml, built by setuptools) into a folder each
command's process finds on its path, and every command run on it; broken plugins are one line, exit 2."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, run_cli, small_model

SIZE = ["--set", "scene.width=80", "--set", "scene.height=48", "--spp", "4", "--quiet"]
KITCHEN = ["--preset", "tabletop", "--set", "scene.objects.families={rolling_pin: 1, mug: 1}"]
KITCHEN += ["--set", "scene.materials.clutter={jade_glaze: 1, ceramic: 1}", *SIZE]


def readme_package() -> dict[str, str]:
    """The plugin package's files as docs/plugins.md shows them (<!-- plugin: PATH --> above each block)."""
    text = (ROOT / "docs" / "plugins.md").read_text()
    return dict(re.findall(r"<!-- plugin: (\S+) -->\n```\w*\n(.*?)```", text, re.S))


def install(files: dict[str, str], where: Path) -> dict:
    """pip-installs the package made of `files` into where/site; the environment that puts it on the path."""
    src = where / "src"
    for path, text in files.items():
        (src / path).parent.mkdir(parents=True, exist_ok=True)
        (src / path).write_text(text)
    pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--no-index"]
    res = subprocess.run([*pip, "--target", str(where / "site"), str(src)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return {"PYTHONPATH": str(where / "site")}


@pytest.fixture(scope="module")
def kitchen(tmp_path_factory):
    files = readme_package()
    assert set(files) == {
        "pyproject.toml",
        "my_kitchen/__init__.py",
        "my_kitchen/materials.yaml",
        "my_kitchen/families.py",
        "my_kitchen/reader.py",
    }
    return install(files, tmp_path_factory.mktemp("kitchen"))


@pytest.fixture(scope="module")
def dataset(kitchen, tmp_path_factory):
    """Three samples rendered by two spawned workers, then grown to four by one process."""
    out = tmp_path_factory.mktemp("plugin_ds") / "ds"
    res = run_cli("render", *KITCHEN, "--out", out, "--num-scenes", 3, "--seed", 5, "--workers", 2, env=kitchen)
    assert res.returncode == 0, res.stderr
    res = run_cli("render", *KITCHEN, "--out", out, "--num-scenes", 4, "--seed", 5, env=kitchen)
    assert res.returncode == 0, res.stderr
    return out


def test_the_family_and_the_template_in_render_stats_and_check(kitchen, dataset):
    scenes = sorted((dataset / "scenes").iterdir())
    assert len(scenes) == 4
    pins = jade = 0
    for s in scenes:
        objects = json.loads((s / "scene.json").read_text())["objects"]
        meta = json.loads((s / "meta.json").read_text())
        pins += sum(o["family"] == "rolling_pin" for o in objects)
        used = {m["template"] for m in meta["materials"].values()}
        jade += "jade_glaze" in used
        drew = any(o["family"] == "rolling_pin" for o in objects) or "jade_glaze" in used
        assert meta.get("plugins") == ({"my-kitchen": "0.1.0"} if drew else None), s.name  # which plugin made it
    assert pins >= 2 and jade >= 2  # drawn in the workers' samples and in the grown one
    manifest = json.loads((dataset / "manifest.json").read_text())
    assert manifest["plugins"]["clearstereo.readers"] == {"flatpairs": {"package": "my-kitchen", "version": "0.1.0"}}

    res = run_cli("stats", dataset, env=kitchen)
    assert res.returncode == 0, res.stderr
    stats = json.loads((dataset / "stats.json").read_text())
    assert stats["placed_families"]["rolling_pin"] == pins  # counted, not dropped

    assert run_cli("check", dataset, "--quiet", env=kitchen).returncode == 0
    target = scenes[1] / "disp_left.pfm"
    before = target.read_bytes()
    target.unlink()
    res = run_cli("check", dataset, "--repair", "--quiet")  # without the plugin: which package to install
    assert res.returncode == 2 and "unknown family" in res.stderr and "not installed here: my-kitchen 0.1.0" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and not target.exists()
    res = run_cli("check", dataset, "--repair", "--quiet", env=kitchen)
    assert res.returncode == 0, res.stderr
    assert target.read_bytes() == before  # re-rendered with the plugin's family, byte for byte


def test_the_reader_in_train_and_evaluate(kitchen, dataset, tmp_path):
    flat = tmp_path / "flat"
    for s in sorted((dataset / "scenes").iterdir())[:2]:
        (flat / s.name).mkdir(parents=True)
        for name in ("left.png", "right.png"):
            shutil.copy(s / name, flat / s.name / name)
        shutil.copy(s / "disp_left.pfm", flat / s.name / "disp.pfm")
    model = small_model(tmp_path / "model.pth")
    res = run_cli(
        "evaluate",
        "--checkpoint",
        model,
        "--dataset",
        f"flatpairs={flat}",
        "--iters",
        2,
        "--out",
        tmp_path / "r.json",
        "--quiet",
        env=kitchen,
    )
    assert res.returncode == 0, res.stderr
    (result,) = json.loads((tmp_path / "r.json").read_text())["results"]
    assert result["dataset"] == "flatpairs" and result["summary"]["All"]["images"] == 2
    assert set(result["summary"]["All"]) == {"epe", "bad2", "images"}  # the reader's own metrics
    res = run_cli(
        "train",
        "--config",
        ROOT / "configs" / "tiny.yaml",
        "--data",
        f"flatpairs={flat}",
        "--steps",
        1,
        "--out",
        tmp_path / "run",
        "--quiet",
        env=kitchen,
    )
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "run" / "checkpoints" / "model_0000001.pth").is_file()
    res = run_cli("evaluate", "--checkpoint", model, "--dataset", f"flatpairs={flat}", "--out", tmp_path / "s.json", "--quiet")
    assert res.returncode == 2 and "dataset 'flatpairs': unknown" in res.stderr  # not installed: not known


BROKEN = {
    "does not import": (
        "my_bad.families",
        "import numpy\nraise ImportError('no module named my_bad_helpers')\n",
        "failed to load: ImportError",
    ),
    "takes a built-in family's name": (
        "my_bad.families",
        "from clearstereo.scenes.description.families import one_part\nfrom clearstereo.scenes.description.scene import Shape\n\n"
        "@one_part('mug', 'clutter')\ndef mug_rand(rng):\n    return 'mug', Shape('box', {'size': [0.1, 0.1, 0.1]})\n",
        "object family 'mug' is registered twice",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_family_plugin_is_one_line(case, tmp_path):
    module, text, said = BROKEN[case]
    group = "clearstereo.families"
    env = install(_package(group, f"bad = {module!r}", {"my_bad/families.py": text}), tmp_path)
    res = run_cli("render", "--preset", "tiny", "--out", tmp_path / "ds", "--num-scenes", 1, "--quiet", env=env)
    assert res.returncode == 2, res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert "plugin 'bad'" in line and "of package my-bad 0.2.0" in line and said in line, line
    assert not (tmp_path / "ds").exists()


def test_a_reader_or_template_plugin_taking_a_built_in_name_is_one_line(tmp_path):
    env = install(_package("clearstereo.readers", "middlebury = 'my_bad:Reader'", {"my_bad/__init__.py": "Reader = int\n"}), tmp_path / "r")
    res = run_cli(
        "evaluate",
        "--checkpoint",
        small_model(tmp_path / "m.pth"),
        "--dataset",
        f"middlebury={tmp_path}",
        "--out",
        tmp_path / "x.json",
        env=env,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "plugin 'middlebury'" in res.stderr and "dataset kind 'middlebury' is registered twice" in res.stderr, res.stderr
    mat = {"my_bad/__init__.py": "MATERIALS = {'ceramic': {'kind': 'diffuse', 'color': [0.5, 0.5, 0.5]}}\n"}
    env = install(_package("clearstereo.materials", "mine = 'my_bad:MATERIALS'", mat), tmp_path / "m")
    res = run_cli("render", "--preset", "tiny", "--out", tmp_path / "ds", "--num-scenes", 1, "--quiet", env=env)
    assert res.returncode == 2 and "material template 'ceramic' is registered twice" in res.stderr and "my-bad 0.2.0" in res.stderr, (
        res.stderr
    )


def _package(group: str, entry: str, files: dict[str, str]) -> dict[str, str]:
    toml = (
        '[build-system]\nrequires = ["setuptools>=61"]\nbuild-backend = "setuptools.build_meta"\n\n'
        f'[project]\nname = "my-bad"\nversion = "0.2.0"\n\n[project.entry-points."{group}"]\n{entry}\n\n'
        '[tool.setuptools]\npackages = ["my_bad"]\n'
    )
    return {"pyproject.toml": toml, "my_bad/__init__.py": "", **files}
