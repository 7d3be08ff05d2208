"""Fewer bytes, nothing lost: --storage compact decodes to the same bits as standard files, --labels leaves out
what a user does not want, and check, stats, preview and the reader follow what each sample holds."""

import numpy as np
import pytest
from conftest import run_cli

from clearstereo import sample_format
from clearstereo.training.readers import ClearStereo, SampleError

TINY = ["--preset", "tiny", "--spp", "2", "--width", "32", "--height", "24", "--num-scenes", "2", "--seed", "6", "--quiet"]


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    root = tmp_path_factory.mktemp("storage")
    for name, extra in (("standard", []), ("compact", ["--storage", "compact"]), ("lean", ["--storage", "compact", "--labels", "none"])):
        res = run_cli("render", *TINY, *extra, "--out", root / name)
        assert res.returncode == 0, res.stderr
    return root


def bits(a):
    return a.dtype, a.shape, np.ascontiguousarray(a).view(np.uint8).tobytes()


def test_compact_files_decode_to_the_same_bits(both):
    for i in range(2):
        a = sample_format.load(both / "standard" / "scenes" / f"{i:06d}")
        b = sample_format.load(both / "compact" / "scenes" / f"{i:06d}")
        for k in sample_format.BY_KEY:
            if k in ("meta", "scene"):
                continue
            if k == "disp_left_layers":
                assert all(bits(a[k][f]) == bits(b[k][f]) for f in sample_format.LAYER_FIELDS)
            elif k == "calib":
                assert a[k] == b[k]
            else:
                assert bits(a[k]) == bits(b[k]), k
        names = sorted(p.name for p in (both / "compact" / "scenes" / f"{i:06d}").iterdir())
        assert "disp_left.exr" in names and "disp_left.pfm" not in names
        assert sample_format.stored(sample_format.read(both / "compact" / "scenes" / f"{i:06d}", "meta")) == (
            "compact",
            sample_format.OPTIONAL_LABELS,
        )


def test_left_out_labels_are_absent_and_everything_follows(both, tmp_path):
    lean = both / "lean"
    folder = lean / "scenes" / "000000"
    names = {p.name for p in folder.iterdir()}
    assert not names & {"disp_right.exr", "depth_left.exr", "disp_left_layers.exr"}
    assert {"disp_left.exr", "disp_left_behind.exr", "class_left.png", "material_left.png"} <= names
    res = run_cli("check", lean, "--quiet")
    assert res.returncode == 0 and "2 of 2 samples good" in res.stdout, res.stdout
    (folder / "disp_left_behind.exr").unlink()  # one a sample always holds: missing, named
    res = run_cli("check", lean, "--quiet")
    assert res.returncode == 1 and "BAD 000000: missing disp_left_behind.exr" in res.stdout, res.stdout
    assert run_cli("stats", both / "compact", "--out", tmp_path / "s").returncode == 0
    res = run_cli("preview", both / "compact", "--out", tmp_path / "p.png", "--tiles", "left", "layers")
    assert res.returncode == 0, res.stderr
    ds = ClearStereo(lean / ".." / "compact", label="layers")
    assert ds[0]["layers"].shape[1:] == ds[0]["disp"].shape
    ds = ClearStereo(lean, label="layers")
    with pytest.raises(SampleError, match="has no layers"):
        ds[1]
    s = ClearStereo(lean)[1]  # the first-surface label reads as from a standard sample
    want = ClearStereo(both / "standard")[1]
    assert bits(s["disp"]) == bits(want["disp"]) and np.array_equal(s["left"], want["left"])


def test_a_dataset_keeps_its_storage_and_labels(both, tmp_path):
    res = run_cli("render", *TINY[:-3], "--num-scenes", 3, "--seed", 6, "--out", both / "compact", "--quiet")
    assert res.returncode == 2 and "storage: compact in the dataset, standard now" in res.stderr and "--set storage=compact" in res.stderr
    res = run_cli("render", *TINY, "--labels", "depth,mirrors", "--out", tmp_path / "x")
    assert (
        res.returncode == 2
        and "--labels: expected some of disp_right, depth, layers, comma-separated (or all, none), got mirrors" in res.stderr
    )
    res = run_cli("render", *TINY, "--set", "labels=[depth,mirrors]", "--out", tmp_path / "x")
    assert (
        res.returncode == 2
        and "--set labels=[depth,mirrors]: expected a list of some of disp_right, depth, layers, got mirrors" in res.stderr
    )
    assert "Traceback" not in res.stderr
