"""Weighted dataset mixtures as a deterministic stream of samples.

Sample position p (0, 1, 2, ...) picks its dataset and item from default_rng([seed, p, 0, attempt]) (attempt
counts re-draws after an unreadable sample with skip_bad) and is augmented with default_rng([seed, p, 1]); rank r of R takes positions (step * R + r) * batch + k. So the stream depends
only on (seed, step, rank): a resumed run reads exactly what an uninterrupted one would have.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from clearstereo.training.augment import AugmentConfig, augment
from clearstereo.training.config import split_spec
from clearstereo.training.readers import LayoutError, SampleError, StereoDataset, open_dataset

log = logging.getLogger("clearstereo.train")


@dataclass
class DataSpec:
    kind: str
    root: str
    weight: float = 1.0


def parse_spec(text: str, where: str = "--data", weighted: bool = True) -> DataSpec:
    """'kind=/path[:weight]' (e.g. sceneflow=/data/sf:1.0, clearstereo-behind=out/glass:0.5); a held-out set
    (`weighted` False: --val, evaluate --dataset) takes no weight, which would otherwise be dropped in silence."""
    parts = split_spec(text)
    if parts is None or not parts[0] or not parts[1]:
        example = "clearstereo=out/demo:0.5" if weighted else "clearstereo=out/demo"
        raise LayoutError(f"{where} {text!r}: expected KIND=PATH{'[:WEIGHT]' if weighted else ''}, e.g. {example}")
    kind, root, weight_text = parts
    head, colon, tail = root.rpartition(":")
    if weighted and colon and weight_text is None and not Path(root).expanduser().exists():
        raise LayoutError(f"{where} {text!r}: the text after ':' is the weight, a number > 0 (got {tail!r}), e.g. {kind}={head}:0.5")
    if weight_text is not None and not weighted:
        raise LayoutError(f"{where} {text!r}: a held-out set takes no weight (give KIND=PATH; weights mix training data)")
    weight = 1.0 if weight_text is None else float(weight_text)
    if weight <= 0:
        raise LayoutError(f"{where} {text!r}: the weight must be > 0")
    return DataSpec(kind, root, weight)


def pick(seed: int, position: int, attempt: int, p: np.ndarray, lengths: list[int]) -> tuple[int, int]:
    """(dataset, item) of a stream position: the stream's one random choice, shared by `drawn`."""
    rng = np.random.default_rng([seed, position, 0, attempt])
    k = int(rng.choice(len(lengths), p=p))
    return k, int(rng.integers(lengths[k]))


def drawn(weights: list[float], lengths: list[int], seed: int, positions: int) -> set[tuple[int, int]]:
    """The distinct (dataset, item) pairs the first `positions` stream positions read (no sample re-drawn as bad):
    what a run of steps x batch x ranks positions sees, known before it runs."""
    w = np.asarray(weights, dtype=np.float64)
    p = w / w.sum()
    return {pick(seed, q, 0, p, lengths) for q in range(positions)}


class MixtureStream(torch.utils.data.Dataset):
    """Index = stream position. Returns tensors ready for the model."""

    def __init__(self, specs: list[DataSpec], augment_cfg: AugmentConfig | None, seed: int, skip_bad: bool = False):
        if not specs:
            raise LayoutError("--data: give at least one dataset, e.g. --data clearstereo=out/demo")
        self.datasets: list[StereoDataset] = [open_dataset(s.kind, s.root) for s in specs]
        w = np.array([s.weight for s in specs], dtype=np.float64)
        self.p, self.lengths = w / w.sum(), [len(d) for d in self.datasets]
        self.aug, self.seed, self.skip_bad = augment_cfg, int(seed), skip_bad
        self.summary = [f"data: {s.kind} {s.root} ({_count(d)}, weight {s.weight:.3g})" for s, d in zip(specs, self.datasets)]
        if augment_cfg is not None:
            for s, d in zip(specs, self.datasets):
                _warn_small_images(s, d, augment_cfg.crop)

    def __len__(self) -> int:  # a stream: the sampler decides how far it goes
        return 2**62

    def _pick(self, position: int, attempt: int) -> tuple[StereoDataset, int]:
        k, i = pick(self.seed, position, attempt, self.p, self.lengths)
        return self.datasets[k], i

    def __getitem__(self, position: int) -> dict:
        skipped = 0
        for attempt in range(100):
            d, i = self._pick(position, attempt)
            try:
                sample = d[i]
                break
            except SampleError as e:
                if not self.skip_bad:
                    raise
                log.warning("skipping bad sample: %s", e)
                skipped += 1
        else:
            raise SampleError(f"{self.datasets[0].root}: 100 bad samples in a row")
        if self.aug is not None:
            sample = augment(sample, np.random.default_rng([self.seed, position, 1]), self.aug)
        return {
            "left": torch.from_numpy(sample["left"]).permute(2, 0, 1).float(),
            "right": torch.from_numpy(sample["right"]).permute(2, 0, 1).float(),
            "disp": torch.from_numpy(np.ascontiguousarray(sample["disp"], dtype=np.float32))[None],
            "valid": torch.from_numpy(np.ascontiguousarray(sample["valid"]))[None],
            "skipped": skipped,
        }


def _warn_small_images(spec: DataSpec, d: StereoDataset, crop: tuple[int, int]) -> None:
    """A crop larger than a dataset's images trains on upscaled images (the crop must fit): say so, once."""
    try:
        h, w = d[0]["left"].shape[:2]
    except (SampleError, IndexError, KeyError):
        return  # the stream says what is wrong with it when it reads it
    if crop[0] > h or crop[1] > w:
        log.warning(
            "augment.crop %dx%d (H x W) is larger than the images of %s (%dx%d): every sample is upscaled %.1fx to fit; "
            "give --set augment.crop=[H,W] below the images' size (multiples of 8)",
            crop[0],
            crop[1],
            spec.root,
            h,
            w,
            max((crop[0] + 8) / h, (crop[1] + 8) / w),
        )


def _count(d: StereoDataset) -> str:
    """'8 samples', or '8 samples: 4 scenes x 2 lighting set-ups' where each set-up is its own item."""
    scenes = len({item.name.split("/")[0] for item in d.items}) if getattr(d, "illuminations", None) == "all" else len(d)
    return f"{len(d)} samples" + (f": {scenes} scenes x {len(d) // scenes} lighting set-ups" if scenes != len(d) else "")


class PositionSampler(torch.utils.data.Sampler):
    """Stream positions of one rank from `start_step` on, `batch` per step."""

    def __init__(self, start_step: int, rank: int, world: int, batch: int, steps: int):
        self.start, self.rank, self.world, self.batch, self.steps = start_step, rank, world, batch, steps

    def __iter__(self):
        for step in range(self.start, self.steps):
            base = (step * self.world + self.rank) * self.batch
            yield from range(base, base + self.batch)

    def __len__(self) -> int:
        return max(0, self.steps - self.start) * self.batch
