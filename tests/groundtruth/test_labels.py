"""Every transparent layer and every material labelled: the layers file against nested closed-form shells and
rendered samples, the material map and the evaluation split by material template."""

import json

import numpy as np
import pytest
from brute_force import TOL_PX
from conftest import MATTE, evaluate_cli, make_scene, rig, run_cli

from clearstereo import sample_format
from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.spec import Material
from clearstereo.scenes.description.scene import Shape, look_at, trs

GLASS = Material(kind="dielectric", ior=1.5)


def test_layers_of_nested_shells_match_closed_form():
    """Three concentric glass spheres around an opaque one, seen along the axis through their centre: the pixel
    ray through the centre crosses 2 x 3 glass surfaces, then the opaque core, at depths z0 -+ r."""
    r = rig(width=33, height=33, f=40.0, baseline=0.1, pose=look_at((0, 0, 0), (0, 0, 1), up=(0, -1, 0)))
    z0 = 4.0
    radii = (1.0, 0.8, 0.6)
    objects = [(Shape("sphere", {"radius": rad, "rings": 64, "segments": 128}), "glass", trs((0, 0, z0))) for rad in radii]
    objects.append((Shape("sphere", {"radius": 0.3, "rings": 64, "segments": 128}), "matte", trs((0, 0, z0))))
    scene = make_scene(objects, materials={"glass": GLASS, "matte": MATTE}, r=r)
    gt = compute_ground_truth(scene)
    c = 16  # the centre pixel looks exactly along the axis: the hits are the spheres' poles (mesh vertices)
    depths = [z0 - 1.0, z0 - 0.8, z0 - 0.6, z0 - 0.3]
    want = [r.fx * r.baseline / z for z in depths]
    got = gt.layers_disp[:, c, c]
    assert len(got[got > 0]) == 4 and np.abs(got[:4] - want).max() <= TOL_PX
    assert list(gt.layers_class[:4, c, c]) == [3, 3, 3, 0] and list(gt.layers_instance[:4, c, c]) == [1, 2, 3, 4]
    assert gt.layers_disp[0][c, c] == gt.disp_left[c, c] and gt.layers_disp[3][c, c] == gt.disp_left_behind[c, c]
    # everywhere: layer 0 is disp_left; the last valid layer is disp_left_behind where that exists
    n = (gt.layers_disp > 0).sum(0)
    last = np.take_along_axis(gt.layers_disp, np.maximum(n - 1, 0)[None], 0)[0]
    assert np.array_equal(gt.layers_disp[0], gt.disp_left)
    behind = gt.disp_left_behind > 0
    assert np.array_equal(last[behind], gt.disp_left_behind[behind])


def test_layers_file_round_trips_and_check_catches_a_wrong_layer(tiny_dataset, tmp_path):
    import shutil

    folder = tiny_dataset / "scenes" / "000001"
    lay = sample_format.read(folder, "disp_left_layers")
    assert np.array_equal(lay["disp"][0], sample_format.read(folder, "disp_left"))
    behind = sample_format.read(folder, "disp_left_behind")
    n = (lay["disp"] > 0).sum(0)
    last = np.take_along_axis(lay["disp"], np.maximum(n - 1, 0)[None], 0)[0]
    assert np.array_equal(last[behind > 0], behind[behind > 0])
    bad = tmp_path / "s"
    shutil.copytree(folder, bad)
    d = lay["disp"].copy()
    d[0] *= 1.01
    sample_format.write(bad, "disp_left_layers", (d, lay["class"], lay["instance"]))
    from clearstereo.dataset.check import check_sample

    assert any("layer 0" in p for p in check_sample(bad))


def test_training_reader_gives_every_label(tiny_dataset):
    from clearstereo.training.readers import open_dataset

    first, behind, layers = (open_dataset(f"clearstereo-{k}", str(tiny_dataset))[1] for k in ("first", "behind", "layers"))
    assert np.array_equal(first["disp"], layers["disp"]) and np.array_equal(layers["layers"][0], first["disp"])
    assert np.array_equal(behind["disp"], first["disp_behind"])
    assert first["material"].dtype == np.uint16 and set(np.unique(first["material"])) - {0} <= set(first["material_names"])


def test_material_map_agrees_with_classes_and_names_templates(tiny_dataset):
    for folder in sample_format.sample_folders(tiny_dataset):
        meta = json.loads((folder / "meta.json").read_text())
        scene = json.loads((folder / "scene.json").read_text())
        mat = sample_format.read(folder, "material_left")
        cls = sample_format.read(folder, "class_left")
        for k, entry in meta["materials"].items():
            assert entry["key"] in scene["materials"] and entry["key"].endswith(entry["template"])
            assert (cls[mat == int(k)] == entry["class"]).all()
        assert np.array_equal(mat > 0, cls != 255)


def test_evaluation_splits_by_material_template(tmp_path):
    """Two glass templates of different names: evaluate reports each, recomputed here from the saved predictions."""
    import torch

    from clearstereo.fileio import read_pfm
    from clearstereo.model.checkpoint import save_model
    from clearstereo.model.config import ModelConfig
    from clearstereo.model.stereo import StereoModel

    (tmp_path / "mats.yaml").write_text("milky_glass: {kind: dielectric, ior: 1.49, roughness: 0.3}\n")
    out = tmp_path / "ds"
    res = run_cli(
        "render",
        "--preset",
        "tiny",
        "--num-scenes",
        3,
        "--spp",
        2,
        "--seed",
        4,
        "--out",
        out,
        "--quiet",
        "--set",
        f"scene.materials.library=[{tmp_path / 'mats.yaml'}]",
        "--set",
        "scene.materials.glass={clear_glass: 1, milky_glass: 1}",
        "--set",
        "scene.objects.families={glassware: 1}",
        "--set",
        "scene.objects.count=[3,3]",
    )
    assert res.returncode == 0, res.stderr
    torch.manual_seed(0)
    save_model(StereoModel(ModelConfig(mono_encoder=None, hidden_dims=(32, 32, 32))), tmp_path / "m.pth")
    res = evaluate_cli(tmp_path / "m.pth", out, tmp_path / "r.json", tmp_path / "pred")
    assert res.returncode == 0, res.stderr
    result = json.loads((tmp_path / "r.json").read_text())["results"][0]
    summary = result["summary"]
    assert "first/material:clear_glass" in summary and "first/material:milky_glass" in summary
    assert "behind/material:milky_glass" in summary
    # recompute one region from the files
    errs = []
    for folder in sample_format.sample_folders(out):
        meta = json.loads((folder / "meta.json").read_text())
        ids = [int(k) for k, v in meta["materials"].items() if v["template"] == "milky_glass"]
        gt = sample_format.read(folder, "disp_left")
        mask = np.isin(sample_format.read(folder, "material_left"), ids) & (gt > 0)
        if mask.any():
            pred = read_pfm(tmp_path / "pred" / "clearstereo" / f"{folder.name}.pfm")
            errs.append(float(np.abs(pred[mask].astype(np.float64) - gt[mask]).mean()))
    assert summary["first/material:milky_glass"]["images"] == len(errs)
    assert summary["first/material:milky_glass"]["epe"] == pytest.approx(float(np.mean(errs)), rel=1e-6)
