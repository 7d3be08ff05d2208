"""The regions every table, results file and chart reports, in their documented order. Each reader declares its
own (training.readers: `regions`, beside its metrics and resolution); this is where they are asked for by kind."""

from __future__ import annotations

import numpy as np

from clearstereo.training.readers import reader


def regions(kind: str, s: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{region name: (ground truth, mask)} for one (resized) sample of dataset kind `kind`."""
    return reader(kind).regions(s)


SPLITS = ("All", "Trans", "NonTrans", "class0", "class1", "class2", "class3", "NonOcc", "Occ")


def region_order(name: str) -> tuple:
    """The documented order of regions in every table, results file and chart: the first-surface label before
    the behind label, then All, Trans, NonTrans, class0-3 (Middlebury: All, NonOcc, Occ), then materials by name."""
    label, _, split = name.rpartition("/")
    material = split.startswith("material:")
    return (("", "first", "behind").index(label) if label in ("", "first", "behind") else 3, material,
            SPLITS.index(split) if split in SPLITS else len(SPLITS), split)  # fmt: skip


def region_group(name: str) -> str:
    """The chart panel a region belongs to: the label (first surface / behind glass) and classes or materials."""
    label, _, split = name.rpartition("/")
    kind = "materials" if split.startswith("material:") else "regions"
    return f"{ {'first': 'first surface', 'behind': 'behind glass'}.get(label, label) }, {kind}" if label else kind
