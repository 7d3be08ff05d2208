"""Several illuminations per scene (render --illuminations K): the same geometry and ground truth under other
lights, the layout on disk, `check`, and the training reader."""

import json

import numpy as np
from conftest import run_cli

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.samplers.illumination import relight
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.schema import from_dict, to_dict


def _gt_bytes(scene) -> bytes:
    gt = compute_ground_truth(scene)
    return b"".join(np.ascontiguousarray(v).tobytes() for _, v in sorted(vars(gt).items()) if isinstance(v, np.ndarray))


def test_an_illumination_changes_the_lights_and_nothing_the_ground_truth_sees():
    cfg = from_dict(SceneConfig, {**preset("room"), "width": 48, "height": 27})
    changed = 0
    for i in range(4):
        seed = sample_seed(6, i)
        scene = scene_rand(seed, cfg)
        base = _gt_bytes(scene)
        for k in (1, 2):
            lit = relight(scene, seed, k, cfg)
            assert [(o.name, o.shape, o.transform) for o in lit.objects] == [(o.name, o.shape, o.transform) for o in scene.objects]
            assert to_dict(lit.rig) == to_dict(scene.rig)
            assert _gt_bytes(lit) == base  # byte-identical ground truth
            assert to_dict(relight(scene, seed, k, cfg)) == to_dict(lit)  # deterministic, whatever K is
            before = (to_dict(scene.lights), to_dict(scene.environment), [scene.materials[o.material].color for o in scene.objects])
            after = (to_dict(lit.lights), to_dict(lit.environment), [lit.materials[o.material].color for o in lit.objects])
            changed += before != after
            assert lit.info["illumination"] == k
    assert changed == 8


def test_illuminations_on_disk_pass_check_and_the_reader_gives_each_one(tmp_path):
    from clearstereo.sample_format import illumination_dir, read
    from clearstereo.training.readers import ClearStereo

    out = tmp_path / "lit"
    r = run_cli("render", "--preset", "tiny", "--num-scenes", "2", "--spp", "4", "--illuminations", "3", "--out", out)
    assert r.returncode == 0, r.stderr
    assert run_cli("check", out).returncode == 0
    sample = out / "scenes" / "000000"
    lighting = json.loads((sample / "illuminations.json").read_text())
    assert [d["illumination"] for d in lighting] == [0, 1, 2] and json.loads((sample / "meta.json").read_text())["illuminations"] == 3
    images = [read(illumination_dir(sample, k), "left") for k in range(3)]
    assert images[0].shape == images[1].shape and not np.array_equal(images[0], images[1])
    assert not (sample / "illuminations" / "1" / "disp_left.pfm").exists()  # one ground truth, in the sample folder

    every = ClearStereo(out)
    assert len(every) == 6 and [it.name for it in every.items[:3]] == ["000000", "000000/1", "000000/2"]
    a, b = every.load(every.items[0]), every.load(every.items[1])
    assert np.array_equal(a["disp"], b["disp"]) and not np.array_equal(a["left"], b["left"])
    assert np.array_equal(b["left"], images[1])
    assert len(ClearStereo(out, illuminations="first")) == 2

    (sample / "illuminations" / "2" / "right.png").unlink()  # a sample missing an illumination is not done
    r = run_cli("check", out)
    assert r.returncode != 0 and "illuminations/2/right.png" in r.stdout + r.stderr
