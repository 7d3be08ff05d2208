"""check's photometric test: a sample whose views the ground truth aligns is good, a right view moved by 1 px is
caught, and a sample with too little texture inside its surfaces is said to be unjudged, never called good by it."""

import numpy as np
import pytest
from conftest import facing_camera, make_scene, rig, run_cli

from clearstereo import sample_format
from clearstereo.dataset.check import check_sample, consistency_problems, load_sample
from clearstereo.dataset.sample import render_sample
from clearstereo.materials.spec import Material, Texture
from clearstereo.render.backends import make_backend
from clearstereo.scenes.description.scene import Shape, trs


def moved(img, by):
    return (
        np.concatenate([np.repeat(img[:, :1], by, 1), img[:, :-by]], 1)
        if by > 0
        else np.concatenate([img[:, -by:], np.repeat(img[:, -1:], -by, 1)], 1)
    )


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    """A textured backdrop and sphere (texture to judge by), and the same in plain grey (none)."""
    root = tmp_path_factory.mktemp("photo")
    textured = Material(kind="diffuse", texture=Texture(kind="noise", scale=16, seed=3, colors=((0.02, 0.02, 0.05), (0.9, 0.8, 0.6))))
    be = make_backend("mitsuba", spp=32)
    out = {}
    for name, mat in (("textured", textured), ("plain", Material(kind="diffuse", color=(0.5, 0.5, 0.5)))):
        scene = make_scene(
            [
                (Shape("quad", {"size": [6.0, 6.0]}), "matte", facing_camera(4.0)),
                (Shape("sphere", {"radius": 0.5}), "matte", trs((0.2, 0, 2.5))),
            ],
            materials={"matte": mat},
            r=rig(width=96, height=64, f=70.0, baseline=0.15),
        )
        out[name] = root / name / "000000"
        render_sample(out[name], scene, be, 3, {})
    return out


def verdict(s):
    unjudged = []
    problems = [p for p in consistency_problems(s, unjudged) if p.startswith("photometric")]
    return problems, unjudged


def test_aligned_views_pass_and_a_moved_right_view_is_caught(samples):
    s = {**load_sample(samples["textured"]), "meta": sample_format.read(samples["textured"], "meta")}
    assert verdict(s) == ([], [])  # judged, and good
    assert check_sample(samples["textured"]) == []
    for by in (1, -1):
        problems, _ = verdict({**s, "right": moved(s["right"], by)})
        assert problems and "standard errors; the ground truth should align best" in problems[0], by


def test_a_sample_without_texture_is_unjudged_not_good(samples):
    s = {**load_sample(samples["plain"]), "meta": sample_format.read(samples["plain"], "meta")}
    problems, unjudged = verdict(s)
    assert problems == [] and unjudged and "textured matte pixels" in unjudged[0]
    problems, _ = verdict({**s, "right": moved(s["right"], 1)})
    assert problems == []  # nothing to see a move by: the reason it is unjudged


def test_a_tiny_room_render_does_not_cry_wolf(tmp_path):
    """The issue's case (two 96x64 rooms at 4 spp, seed 3), where the rule before found a sample BAD."""
    out = tmp_path / "ds"
    res = run_cli("render", "--preset", "room", "--num-scenes", 2, "--width", 96, "--height", 64, "--spp", 4, "--seed", 3,
                  "--out", out, "--quiet")  # fmt: skip
    assert res.returncode == 0, res.stderr
    res = run_cli("check", out, "--quiet")
    assert res.returncode == 0 and "2 of 2 samples good" in res.stdout, res.stdout
    assert "unjudged by the photometric test" in res.stdout  # 96x64 at 4 spp: too little texture to vouch for
