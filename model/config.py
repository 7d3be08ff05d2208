"""Typed options of the stereo model (one class; RAFT-Stereo is `mono_encoder: null`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from model.fusion import DEFAULT_LBP_OFFSETS


@dataclass
class ModelConfig:
    mono_encoder: Literal["vitl", "vitb", "vits"] | None = "vitl"  # DepthAnything V2 size; None = RAFT-Stereo
    global_fusion: bool = True  # GF after the last iteration (fused model only)
    # Which predictions training returns: ILF only, ILF + registered mono depth, or everything (the default).
    train_outputs: Literal["ilf", "registration", "fusion"] = "fusion"
    iters: int = 32  # evaluation iterations (training uses its own count)
    hidden_dims: tuple[int, int, int] = (128, 128, 128)
    n_gru_layers: int = 3
    n_downsample: int = 2
    corr_implementation: Literal["reg", "alt"] = "reg"
    corr_levels: int = 4
    corr_radius: int = 4
    context_norm: Literal["batch", "group", "instance", "none"] = "batch"
    lbp_offsets: list[tuple[int, int]] = field(default_factory=lambda: [tuple(o) for o in DEFAULT_LBP_OFFSETS])
    modulation_ratio: float = 1.0  # r in delta * (1 + G * r * s(t))
    modulation_alg: Literal["linear", "sigmoid"] = "linear"
    mixed_precision: bool = False  # autocast for the networks; correlation and fusion stay float32
    amp_dtype: Literal["bfloat16", "float16"] = "bfloat16"
    # Run the feature and context encoders in channels-last memory: oneDNN's convolutions are up to 1.5x faster
    # in NHWC on CPU (and tensor cores want it under autocast). The GRU loop stays NCHW, where the channel
    # concatenations would cost more than the convolutions gain. Same values either way (float rounding).
    channels_last_encoders: bool = True
    # Training only: recompute each GRU update in the backward pass instead of storing its activations
    # (memory of the iterations drops from O(iters) to O(1) at the cost of one more update per iteration).
    checkpoint_updates: bool = False

    def __post_init__(self):
        if self.n_gru_layers not in (1, 2, 3):
            raise ValueError("n_gru_layers: expected 1, 2 or 3")
        if self.n_downsample != 2 and self.mono_encoder is not None:
            raise ValueError("n_downsample: the fused model works at 1/4 resolution (2)")
        if self.mono_encoder is None and self.global_fusion and self.train_outputs != "fusion":
            raise ValueError("train_outputs: only the fused model has registration/fusion stages")
        if self.amp_dtype not in ("bfloat16", "float16"):
            raise ValueError(f"amp_dtype: expected 'bfloat16' or 'float16', got {self.amp_dtype!r}")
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
