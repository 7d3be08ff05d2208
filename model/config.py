"""Typed options of the stereo model, in two parts:

- `ModelConfig`, the architecture (one class; RAFT-Stereo is `mono_encoder: null`): what the state dict and the
  arithmetic depend on. Checkpoints store it, with the iteration counts the model was trained and validated with.
- `RunOptions`, how this process runs the network (iterations, correlation implementation, autocast, memory
  layout, checkpointed updates, which outputs training reads). Never stored: they come from the command.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field
from typing import Literal

from clearstereo.model.fusion import DEFAULT_LBP_OFFSETS

CheckpointUpdates = Literal["none", "convolutions", "all"]
CHECKPOINT_UPDATES = typing.get_args(CheckpointUpdates)
OFFICIAL_TRAIN_ITERS = 22  # the official recipe's train_iters
OFFICIAL_VALID_ITERS = 32  # and valid_iters (the evaluation protocol)


@dataclass
class ModelConfig:
    mono_encoder: Literal["vitl", "vitb", "vits"] | None = "vitl"  # DepthAnything V2 size; None = RAFT-Stereo
    global_fusion: bool = True  # GF after the last iteration (fused model only)
    hidden_dims: tuple[int, int, int] = (128, 128, 128)
    n_gru_layers: int = 3
    n_downsample: int = 2
    corr_levels: int = 4
    corr_radius: int = 4
    context_norm: Literal["batch", "group", "instance", "none"] = "batch"
    lbp_offsets: list[tuple[int, int]] = field(default_factory=lambda: [tuple(o) for o in DEFAULT_LBP_OFFSETS])
    modulation_ratio: float = 1.0  # r in delta * (1 + G * r * s(t))
    modulation_alg: Literal["linear", "sigmoid"] = "linear"

    def __post_init__(self):
        if self.n_gru_layers not in (1, 2, 3):
            raise ValueError("n_gru_layers: expected 1, 2 or 3")
        if self.n_downsample != 2 and self.mono_encoder is not None:
            raise ValueError("n_downsample: the fused model works at 1/4 resolution (2)")
        if not self.lbp_offsets:
            raise ValueError("lbp_offsets: expected at least one (dy, dx) offset")

    @property
    def fused(self) -> bool:
        return self.mono_encoder is not None

    @property
    def corr_planes(self) -> int:
        return self.corr_levels * (2 * self.corr_radius + 1)

    def modulation_weight(self, t: int, iters: int) -> float:
        """s(t): how much the guidance re-weights iteration t (0 for the first; the disparity is unreliable early)."""
        if self.modulation_alg == "linear":
            return self.modulation_ratio * t / iters
        return self.modulation_ratio / (1 + math.exp(-2 * (t - 5)))


@dataclass
class RunOptions:
    iters: int = OFFICIAL_VALID_ITERS  # GRU iterations when forward() is not given a count
    corr_implementation: Literal["reg", "alt"] = "reg"  # alt: the volume in row blocks, same values, O(1) memory
    mixed_precision: bool = False  # autocast for the networks; correlation, guidance and fusion stay float32
    amp_dtype: Literal["bfloat16", "float16"] = "bfloat16"
    # Run the feature and context encoders in channels-last memory (oneDNN's NHWC convolutions are faster on
    # CPU). Opt-in: at 384x1248 x 32 iterations it moved the disparity up to 0.015 px from the official output,
    # ten times the official code's own 1- vs 2-thread noise (the GRU amplifies the rounding differences).
    channels_last_encoders: bool = False
    # Training only: what each GRU update keeps for the backward pass. "none" keeps every activation; "all"
    # recomputes the whole update in the backward pass (one more update per iteration); "convolutions" keeps only
    # the convolutions' outputs and recomputes the cheap element-wise rest. Same gradients, bit for bit. At
    # 224x512, 22 iterations, ViT-L: peak RSS 6.4 / 4.0 / 4.9 GB, step time +0 / +11 / +6 %. (true/false: all/none)
    checkpoint_updates: CheckpointUpdates | bool = "none"
    # Which predictions training returns: ILF only, ILF + registered mono depth, or everything (the default).
    train_outputs: Literal["ilf", "registration", "fusion"] = "fusion"
    # torch.compile the GRU update block and the global fusion, the small ops run once per iteration (on a GPU
    # most of the time between the big convolutions); compiled on the first forward.
    compile: bool = False

    def __post_init__(self):
        if isinstance(self.checkpoint_updates, bool):  # the on/off switch of earlier versions
            self.checkpoint_updates = "all" if self.checkpoint_updates else "none"
        if self.checkpoint_updates not in CHECKPOINT_UPDATES:
            raise ValueError(f"checkpoint_updates: expected one of {', '.join(CHECKPOINT_UPDATES)}, got {self.checkpoint_updates!r}")
        if self.iters < 1:
            raise ValueError(f"iters: expected >= 1, got {self.iters}")


@dataclass
class Iterations:
    """The iteration counts a checkpoint was trained and validated with (stored beside the architecture)."""

    train: int = OFFICIAL_TRAIN_ITERS
    valid: int = OFFICIAL_VALID_ITERS
