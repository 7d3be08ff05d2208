"""Stereo dataset readers. Each sample is a dict of numpy arrays:
left, right (H, W, 3) uint8 RGB; disp (H, W) float32, positive (x_left - x_right); valid (H, W) bool;
and where the dataset has them: occ (bool, True = visible in the right view), cls (uint8 material class 0-3,
255 = unknown); plus `name` and `sparse` (True when the ground truth is not dense).

A reader is built on a root folder laid out as published; a missing root names the expected layout, and a
corrupt or truncated file raises `SampleError` naming the file.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.errors import UserError
from clearstereo.fileio import read_pfm, read_png, read_rgb


class SampleError(UserError, ValueError):
    """A file of a sample cannot be read; the message names it."""


class LayoutError(UserError, ValueError):
    """A dataset root does not hold the expected layout."""


def read_image(path: Path) -> np.ndarray:
    try:
        return read_rgb(path)
    except ValueError as e:
        raise SampleError(str(e)) from None


def read_disparity_pfm(path: Path) -> np.ndarray:
    try:
        d = read_pfm(path)
    except (OSError, ValueError) as e:
        raise SampleError(f"{path}: cannot read PFM ({e})") from None
    return d[..., 0] if d.ndim == 3 else d


def read_mask_png(path: Path) -> np.ndarray:
    img = read_image_raw(path)
    return img[..., 0] if img.ndim == 3 else img


def read_image_raw(path: Path) -> np.ndarray:
    """The stored values (uint8, or uint16 for 16-bit PNGs), no conversion."""
    try:
        return read_png(path)
    except ValueError as e:
        raise SampleError(str(e)) from None


def _require(root: Path, found: list, layout: str) -> None:
    if not root.is_dir():
        raise LayoutError(f"{root}: no such folder (expected {layout})")
    if not found:
        raise LayoutError(f"{root}: no samples found (expected {layout})")


@dataclass
class Item:
    name: str
    paths: dict


class StereoDataset:
    """Base: a list of items, each read on demand by `load`, and the paper's evaluation protocol for its kind of
    data (training.evaluation): the metrics its tables report, the resolution it is evaluated at, its regions."""

    sparse = False
    layout = ""
    metrics: tuple[str, ...] = ()  # every reader names its own (the registry test holds it)
    resolution = "full"

    @classmethod
    def regions(cls, s: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """{region name: (ground truth, mask)} of one (resized) sample; All: every valid pixel."""
        return {"All": (s["disp"], s["valid"])}

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.items = self.scan()
        _require(self.root, self.items, self.layout)

    def scan(self) -> list[Item]:
        raise NotImplementedError

    def load(self, item: Item) -> dict:
        raise NotImplementedError

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> dict:
        item = self.items[i]
        s = self.load(item)
        s.setdefault("name", item.name)
        s.setdefault("sparse", self.sparse)
        h, w = s["left"].shape[:2]
        for k in ("right", "disp", "valid"):
            if s[k].shape[:2] != (h, w):
                raise SampleError(f"{self.root}/{item.name}: {k} is {s[k].shape[:2]}, left is {(h, w)}")
        return s


class ClearStereo(StereoDataset):
    """clearstereo's own `render` output. label: 'first' (surface, glass included) or 'behind' (seen through)."""

    layout = "<root>/scenes/<index>/{left.png, right.png, disp_left.pfm, disp_left_behind.pfm, occ_left.png, class_left.png}"
    # (and illuminations/<k>/{left.png, right.png} for a dataset rendered with --illuminations K)
    # first: the first surface (glass included); behind: what glass hides; layers: the first surface as `disp`
    # plus every layer up to the first opaque surface as `layers` (L, H, W).
    LABELS = {"first": "disp_left", "behind": "disp_left_behind", "layers": "disp_left"}
    metrics = ("epe", "rmse", "bad1", "bad2", "bad3")

    @classmethod
    def regions(cls, s):
        """Both labels (first surface, behind glass), each All / Trans / NonTrans / class 0-3 by the material
        class of the first surface, and by its material template (new material classes told apart by name)."""
        out = {}
        for label, key in (("first", "disp_first"), ("behind", "disp_behind")):
            g = s[key]
            v = g > 0
            out[f"{label}/All"] = (g, v)
            out[f"{label}/Trans"] = (g, v & (s["cls"] == 3))
            out[f"{label}/NonTrans"] = (g, v & (s["cls"] != 3))
            for c in range(4):
                out[f"{label}/class{c}"] = (g, v & (s["cls"] == c))
            for name in sorted(set(s.get("material_names", {}).values())):
                ids = [i for i, n in s["material_names"].items() if n == name]
                out[f"{label}/material:{name}"] = (g, v & np.isin(s["material"], ids))
        return out

    # illuminations: "all" makes each lighting set-up of a sample (render --illuminations K) its own item, with
    # the sample's ground truth (named <index> for the first, <index>/<k> for the others); "first" keeps one.
    ILLUMINATIONS = ("all", "first")

    def __init__(self, root, label: str = "first", illuminations: str = "all"):
        if label not in self.LABELS:
            raise ValueError(f"label: expected one of {', '.join(self.LABELS)}, got {label!r}")
        if illuminations not in self.ILLUMINATIONS:
            raise ValueError(f"illuminations: expected one of {', '.join(self.ILLUMINATIONS)}, got {illuminations!r}")
        self.label, self.illuminations = label, illuminations
        super().__init__(root)

    def scan(self):
        """The samples the manifest counts (whole when counted) whose folders are there, each with the
        illuminations its config made: one listing of scenes/, no file opened a sample, so a 100,000-sample
        dataset is indexed in a second. Without the manifest's record (a dataset of an older version), each
        folder is looked at."""
        counted = sample_format.counted_samples(self.root)
        if counted is None:
            return self._scan_folders()
        indices, k_all = counted
        k_all = k_all if self.illuminations == "all" else 1
        items = []
        for i in indices:
            f = sample_format.sample_dir(self.root, i)
            items.append(Item(f.name, {"dir": f, "images": f}))
            items += [Item(f"{f.name}/{k}", {"dir": f, "images": sample_format.illumination_dir(f, k)}) for k in range(1, k_all)]
        return items

    def _scan_folders(self):
        items = []
        for f in sample_format.sample_folders(self.root):
            if not (f / "meta.json").is_file():
                continue
            items.append(Item(f.name, {"dir": f, "images": f}))
            if self.illuminations == "all":
                k = 1
                while (sample_format.illumination_dir(f, k) / "left.png").is_file():
                    items.append(Item(f"{f.name}/{k}", {"dir": f, "images": sample_format.illumination_dir(f, k)}))
                    k += 1
        return items

    def load(self, item):
        d = item.paths["dir"]
        try:
            keys = ["left", "right", "disp_left", "disp_left_behind", "occ_left", "class_left", "material_left", "meta"]
            s = sample_format.load(d, keys)
            if self.label == "layers":
                if "layers" not in sample_format.stored(s["meta"])[1]:
                    raise SampleError(f"{d}: label layers, but the sample has no layers (rendered with --labels leaving them out)")
                s["disp_left_layers"] = sample_format.read(d, "disp_left_layers")
            if item.paths["images"] != d:  # another illumination: its own views, the sample's ground truth
                s["left"] = sample_format.read(item.paths["images"], "left")
                s["right"] = sample_format.read(item.paths["images"], "right")
        except (OSError, ValueError) as e:
            raise SampleError(str(e)) from None
        disp = s[self.LABELS[self.label]]
        return {
            "left": s["left"],
            "right": s["right"],
            "disp": disp,
            "valid": disp > 0,
            "occ": s["occ_left"] == sample_format.VISIBLE,
            "cls": s["class_left"],
            "disp_first": s["disp_left"],
            "disp_behind": s["disp_left_behind"],
            "material": s["material_left"],  # id + 1 of the first surface's material; names below
            "material_names": {int(k): v["template"] for k, v in s["meta"].get("materials", {}).items()},
            **({"layers": s["disp_left_layers"]["disp"]} if self.label == "layers" else {}),
        }


class SceneFlow(StereoDataset):
    """FlyingThings3D / Monkaa / Driving: frames_{cleanpass,finalpass}/.../{left,right}/NNNN.png, disparity/... .pfm.
    split: 'train' (Things TRAIN + Monkaa + Driving) or 'test' (Things TEST)."""

    layout = "<root>/**/frames_{cleanpass,finalpass}/.../left/NNNN.png with disparity/.../left/NNNN.pfm"
    metrics = ("epe", "bad1", "bad3")  # All: finite, |d| < 512

    def __init__(self, root, split: str = "train", passes=("cleanpass", "finalpass")):
        self.split, self.passes = split, passes
        super().__init__(root)

    def scan(self):
        items = []
        for p in self.passes:
            for left in sorted(self.root.glob(f"**/frames_{p}/**/left/*.png")):
                rel = left.as_posix()
                is_test = "/TEST/" in rel
                is_things = "/TRAIN/" in rel or is_test
                if (self.split == "test") != is_test or (self.split == "test" and not is_things):
                    continue
                disp = Path(rel.replace(f"frames_{p}", "disparity").replace(".png", ".pfm"))
                right = Path(rel.replace("/left/", "/right/"))
                items.append(Item(left.relative_to(self.root).as_posix(), {"left": left, "right": right, "disp": disp}))
        return items

    def load(self, item):
        disp = read_disparity_pfm(item.paths["disp"])
        return {
            "left": read_image(item.paths["left"]),
            "right": read_image(item.paths["right"]),
            "disp": disp,
            "valid": np.isfinite(disp) & (np.abs(disp) < 512),
        }


class Booster(StereoDataset):
    """Booster train/balanced: <Scene>/camera_00/im*.png, camera_02/im*.png, disp_00.npy, mask_00.png, mask_cat.png."""

    layout = "<root>/<Scene>/{camera_00/im*.png, camera_02/im*.png, disp_00.npy, mask_00.png, mask_cat.png}"
    sparse = True
    metrics = ("epe", "rmse", "bad2", "bad3", "bad5", "bad6", "bad8")
    resolution = "quarter"  # as its benchmark; valid where GT > 1 after scaling

    @classmethod
    def regions(cls, s):
        """All / Trans / NonTrans / class 0-3 (mask_cat.png)."""
        gt, valid = s["disp"], s["valid"] & (s["disp"] > 1.0)
        out = {"All": (gt, valid)}
        if "cls" in s:
            out["Trans"] = (gt, valid & (s["cls"] == 3))
            out["NonTrans"] = (gt, valid & (s["cls"] != 3))
            for c in range(4):
                out[f"class{c}"] = (gt, valid & (s["cls"] == c))
        return out

    def scan(self):
        items = []
        for scene in sorted(p for p in self.root.iterdir() if p.is_dir()) if self.root.is_dir() else []:
            for left in sorted((scene / "camera_00").glob("im*.png")):
                items.append(Item(f"{scene.name}/{left.name}", {"left": left, "right": scene / "camera_02" / left.name, "scene": scene}))
        return items

    def load(self, item):
        scene = item.paths["scene"]
        try:
            disp = np.load(scene / "disp_00.npy").astype(np.float32)
        except (OSError, ValueError) as e:
            raise SampleError(f"{scene / 'disp_00.npy'}: cannot read ({e})") from None
        out = {"left": read_image(item.paths["left"]), "right": read_image(item.paths["right"]), "disp": disp, "valid": disp > 0}
        if (scene / "mask_00.png").is_file():
            out["occ"] = read_mask_png(scene / "mask_00.png") > 127
        if (scene / "mask_cat.png").is_file():
            out["cls"] = read_mask_png(scene / "mask_cat.png").astype(np.uint8)
        return out


class Middlebury(StereoDataset):
    """MiddEval3 training{F,H,Q}/<Scene>/{im0,im1}.png + disp0GT.pfm + mask0nocc.png, or the 2014 layout
    <Scene>/{im0,im1}.png + disp0.pfm. ETH3D two-view uses the same files."""

    layout = "<root>/<Scene>/{im0.png, im1.png, disp0GT.pfm (or disp0.pfm), mask0nocc.png}"
    sparse = True
    metrics = ("epe", "bad2")

    @classmethod
    def regions(cls, s):
        """All (finite GT) / NonOcc (mask0nocc == 255) / Occ."""
        out = {"All": (s["disp"], s["valid"])}
        if "occ" in s:
            out["NonOcc"] = (s["disp"], s["valid"] & s["occ"])
            out["Occ"] = (s["disp"], s["valid"] & ~s["occ"])
        return out

    def scan(self):
        items = []
        for scene in sorted(p for p in self.root.iterdir() if p.is_dir()) if self.root.is_dir() else []:
            gt = scene / "disp0GT.pfm" if (scene / "disp0GT.pfm").is_file() else scene / "disp0.pfm"
            if (scene / "im0.png").is_file() and gt.is_file():
                items.append(Item(scene.name, {"dir": scene, "gt": gt}))
        return items

    def load(self, item):
        d = item.paths["dir"]
        disp = read_disparity_pfm(item.paths["gt"])
        finite = np.isfinite(disp)  # inf marks pixels without ground truth
        out = {
            "left": read_image(d / "im0.png"),
            "right": read_image(d / "im1.png"),
            "disp": np.where(finite, disp, 0).astype(np.float32),
            "valid": finite,
        }
        if (d / "mask0nocc.png").is_file():
            out["occ"] = read_mask_png(d / "mask0nocc.png") == 255
        return out


class ETH3D(Middlebury):
    layout = "<root>/<scene>/{im0.png, im1.png, disp0GT.pfm, mask0nocc.png} (two_view_training)"
    metrics = ("epe", "bad1")

    @classmethod
    def regions(cls, s):
        return {"All": (s["disp"], s["valid"])}  # All (finite GT), as its benchmark reports


class KITTI(StereoDataset):
    """KITTI 2015 (image_2, image_3, disp_occ_0) or 2012 (colored_0, colored_1, disp_occ); uint16 PNG / 256."""

    layout = "<root>/{image_2, image_3, disp_occ_0}/NNNNNN_10.png (2015) or {colored_0, colored_1, disp_occ} (2012)"
    sparse = True
    metrics = ("epe", "bad3")

    @classmethod
    def regions(cls, s):
        return {"All": (s["disp"], s["valid"] & (s["disp"] > 0))}  # All (GT > 0)

    def scan(self):
        for left_dir, right_dir, disp_dir in (("image_2", "image_3", "disp_occ_0"), ("colored_0", "colored_1", "disp_occ")):
            if (self.root / left_dir).is_dir():
                return [
                    Item(p.name, {"left": p, "right": self.root / right_dir / p.name, "disp": self.root / disp_dir / p.name})
                    for p in sorted((self.root / left_dir).glob("*_10.png"))
                ]
        return []

    def load(self, item):
        raw = read_image_raw(item.paths["disp"])
        if raw.dtype != np.uint16:
            raise SampleError(f"{item.paths['disp']}: expected a 16-bit PNG, got {raw.dtype}")
        disp = raw.astype(np.float32) / 256.0
        return {"left": read_image(item.paths["left"]), "right": read_image(item.paths["right"]), "disp": disp, "valid": disp > 0}


class TranScene(StereoDataset):
    """TranScene: {TRAIN,TEST}/*/*/left/img/*.jpg; disparity from left/disparity (the paper's mapping) or, with
    label 'foreground'/'background', from those folders (PFM)."""

    layout = "<root>/{TRAIN,TEST}/<a>/<b>/{left,right}/img/*.jpg with left/disparity/*.pfm"
    metrics = ("epe", "rmse", "bad1", "bad2", "bad3")

    def __init__(self, root, split: str = "TRAIN", label: str = "disparity"):
        self.split, self.label = split, label
        super().__init__(root)

    def scan(self):
        return [Item(p.relative_to(self.root).as_posix(), {"left": p}) for p in sorted(self.root.glob(f"{self.split}/*/*/left/img/*.jpg"))]

    def load(self, item):
        left = item.paths["left"]
        right = Path(left.as_posix().replace("/left/", "/right/"))
        disp_path = Path(left.as_posix().replace("/img/", f"/{self.label}/")).with_suffix(".pfm")
        disp = read_disparity_pfm(disp_path)
        return {"left": read_image(left), "right": read_image(right), "disp": np.abs(disp), "valid": np.isfinite(disp) & (disp != 0)}


READERS = {  # the built-in readers; readers() adds the plugins'
    "clearstereo": ClearStereo,
    "sceneflow": SceneFlow,
    "booster": Booster,
    "middlebury": Middlebury,
    "eth3d": ETH3D,
    "kitti": KITTI,
    "transcene": TranScene,
}


@functools.cache
def readers() -> dict[str, type[StereoDataset]]:
    """Every reader by kind: the built-in ones, then each `clearstereo.readers` plugin's (a StereoDataset subclass,
    by its entry point's name)."""
    from clearstereo.plugins import PluginError, plugins

    out = dict(READERS)
    for p in plugins("clearstereo.readers"):
        if p.name in out or "-" in p.name:
            why = "is registered twice (built in or by another plugin)" if p.name in out else "may not hold '-' (it starts a variant)"
            raise PluginError(f"{p.where()}: dataset kind {p.name!r} {why}")
        cls = p.load()
        if not (isinstance(cls, type) and issubclass(cls, StereoDataset)):
            raise PluginError(f"{p.where()}: expected a subclass of clearstereo.training.readers.StereoDataset, got {cls!r}")
        out[p.name] = cls
    return out


def reader(kind: str) -> type[StereoDataset]:
    """The reader class of a dataset kind, variants included ('clearstereo-behind' -> ClearStereo)."""
    base = kind.partition("-")[0]
    known = readers()
    if base not in known:
        raise LayoutError(
            f"dataset {kind!r}: unknown (available: {', '.join(known)}, sceneflow-test, clearstereo-behind, clearstereo-layers)"
        )
    return known[base]


def open_dataset(kind: str, root: str, **options) -> StereoDataset:
    """`kind` may carry a variant: 'clearstereo-behind', 'sceneflow-test'."""
    base, _, variant = kind.partition("-")
    cls = reader(kind)
    if variant:
        if base == "sceneflow" and variant == "test":
            options["split"] = "test"
        elif base == "clearstereo" and variant in ("behind", "first", "layers"):
            options["label"] = variant
        else:
            raise LayoutError(f"dataset {kind!r}: unknown variant {variant!r}")
    return cls(root, **options)
