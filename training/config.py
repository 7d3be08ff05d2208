"""Typed training configuration (YAML/TOML file + --set overrides + flags)."""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from clearstereo.model.config import OFFICIAL_TRAIN_ITERS, OFFICIAL_VALID_ITERS, CheckpointUpdates, ModelConfig
from clearstereo.schema import layered_config, read_mapping, resolve_path
from clearstereo.training.augment import AugmentConfig

# Which predictions each stage trains on (model.train_outputs) and which parameters it updates.
STAGE_OUTPUTS = {"ilf": "ilf", "registration": "registration", "fusion": "fusion", "end-to-end": "fusion"}


@dataclass
class TrainConfig:
    model: ModelConfig = field(default_factory=ModelConfig)
    stage: Literal["ilf", "registration", "fusion", "end-to-end"] = "end-to-end"
    train_mono: bool = False  # end-to-end only: also update DepthAnything (official recipes never do)
    init: str | None = None  # official .pth or clearstereo checkpoint to start from
    mono_weights: str | None = None  # DepthAnything V2 release file for the mono encoder
    data: list[str] = field(default_factory=list)  # KIND=PATH[:WEIGHT]
    val: list[str] = field(default_factory=list)
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    batch_size: int = 8
    train_iters: int = OFFICIAL_TRAIN_ITERS  # GRU iterations per training step (the official recipe's)
    valid_iters: int = OFFICIAL_VALID_ITERS  # iterations for validation; stored in checkpoints as what predict/evaluate default to
    # How the network runs (never stored in checkpoints; see model.config.RunOptions).
    corr_implementation: Literal["reg", "alt"] = "reg"
    channels_last_encoders: bool = False
    checkpoint_updates: CheckpointUpdates | bool = "convolutions"  # what GRU updates keep for backward (RunOptions)
    steps: int = 100_000
    lr: float = 2e-4
    weight_decay: float = 1e-5
    gamma: float = 0.9
    grad_clip: float = 1.0
    amp: Literal["none", "bf16", "fp16"] = "none"
    compile: bool = False  # torch.compile the GRU update block and the global fusion (model.config.RunOptions)
    device: str = "auto"  # auto (a GPU when there is one) | cpu | cuda; under torchrun each process takes cuda:LOCAL_RANK
    seed: int = 0
    num_workers: int = 2
    skip_bad: bool = False
    deterministic: bool = False  # torch deterministic algorithms (resume reproduces losses exactly)
    threads: int | None = None
    log_every: int = 1
    image_every: int = 500
    checkpoint_every: int = 1000
    val_every: int = 1000
    val_samples: int = 20

    def __post_init__(self):
        if isinstance(self.checkpoint_updates, bool):  # the on/off switch of earlier versions (config.json of older runs)
            self.checkpoint_updates = "all" if self.checkpoint_updates else "none"
        if self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed}")
        if self.batch_size < 1 or self.steps < 1 or self.train_iters < 1 or self.valid_iters < 1:
            raise ValueError("batch_size/steps/train_iters/valid_iters: expected >= 1")
        if self.stage != "end-to-end" and self.train_mono:
            raise ValueError("train_mono: only with stage end-to-end")
        if self.stage != "end-to-end" and not self.model.fused:
            raise ValueError(f"stage: {self.stage!r} needs the fused model (model.mono_encoder)")
        if self.checkpoint_every < 1 or self.val_every < 1 or self.log_every < 1:
            raise ValueError("*_every: expected >= 1")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ValueError(f"device: expected auto, cpu or cuda, got {self.device!r}")


def load_train_config(path: str | None, sets: list[str] = (), mapping: dict | None = None, where: str = "defaults", **flags) -> TrainConfig:
    """Config file (or, without one, `mapping`, named `where` in errors) < --set KEY=VALUE < explicit flags; a
    flag and a --set that disagree are refused. Paths in the file (init, mono_weights, data and val roots)
    resolve against the file's folder. Each layer is checked on its own, so an error names where the bad value
    came from."""
    data = read_mapping(path) if path else copy.deepcopy(mapping or {})
    if path:
        base = Path(path).resolve().parent
        for key in ("init", "mono_weights"):
            if isinstance(data.get(key), str):
                data[key] = resolve_path(data[key], base)
        for key in ("data", "val"):
            if isinstance(data.get(key), list):
                data[key] = [_resolve_spec(v, base) if isinstance(v, str) else v for v in data[key]]
    fields = {k: (f"--{k.replace('_', '-')}", v) for k, v in flags.items()}
    return layered_config(TrainConfig, data, path or where, list(sets), fields, "lr=1e-4")


_WEIGHT = re.compile(r"(.*):([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?)")


def split_spec(text: str) -> tuple[str, str, str | None] | None:
    """KIND=PATH[:WEIGHT] -> (kind, path, weight text or None); None where there is no '='. A trailing ':number'
    is the weight, so paths may hold colons."""
    kind, sep, rest = text.partition("=")
    if not sep:
        return None
    m = _WEIGHT.fullmatch(rest)
    return (kind, m.group(1), m.group(2)) if m else (kind, rest, None)


def _resolve_spec(text: str, base: Path) -> str:
    """KIND=PATH[:WEIGHT] with a relative PATH made absolute against `base`."""
    parts = split_spec(text)
    if parts is None:
        return text
    kind, path, weight = parts
    return f"{kind}={resolve_path(path, base)}{'' if weight is None else ':' + weight}"
