"""Checkpoints: official `.pth` files (with or without `module.`), DepthAnything V2 weights, and our own.

Loading is strict by default and explains itself: a mismatch raises `CheckpointError` listing missing,
unexpected and mis-shaped keys (the official evaluation's silent `strict=False` hid such mistakes).
Files are read with `weights_only=True`, so a checkpoint cannot run code.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import torch

from clearstereo.errors import UserError
from clearstereo.fileio import atomic_write, describe_file
from clearstereo.model.config import Iterations, ModelConfig, RunOptions
from clearstereo.model.dinov2 import VIT_CONFIGS
from clearstereo.model.stereo import StereoModel

# A JSON string beside the weights, ignored by the official loader: {"architecture": ModelConfig,
# "iterations": {"train": N, "valid": M}}. Run options (autocast, layout, correlation) are never stored.
CONFIG_KEY = "clearstereo.model_config"
# Run-time fields that checkpoints of clearstereo 0.1 stored inside the architecture; dropped on reading.
_LEGACY_RUN_FIELDS = (
    "iters",
    "corr_implementation",
    "mixed_precision",
    "amp_dtype",
    "channels_last_encoders",
    "checkpoint_updates",
    "train_outputs",
)
LBP_KEY = "lbp_encoder.lbp_conv.weight"


class CheckpointError(UserError, ValueError):
    """A checkpoint that cannot be read or does not fit the model; the message names the file and keys."""


def _load(path: Path):
    """Memory-mapped where the file allows (the zip format, PyTorch >= 1.6): the weights are read as the
    model uses them instead of held twice while loading (a ViT-L checkpoint is 1.4 GB)."""
    try:
        return torch.load(path, map_location="cpu", weights_only=True, mmap=True)
    except RuntimeError as e:
        if "mmap" not in str(e):  # the legacy format cannot be mapped; anything else is a real error
            raise
        return torch.load(path, map_location="cpu", weights_only=True)


def read_state_dict(path: str | os.PathLike) -> tuple[dict[str, torch.Tensor], dict | None]:
    """(bare state dict without `module.`, our model config or None)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    what = describe_file(path)
    if not what.startswith(("a zip archive", "a Python pickle")):
        raise CheckpointError(f"{path}: {what}, not a PyTorch checkpoint (.pth: an official or a clearstereo one)")
    try:
        obj = _load(path)
    except Exception as e:  # UnpicklingError for code-carrying pickles, RuntimeError for corrupt zips
        raise CheckpointError(
            f"{path}: refused or unreadable as a plain weights file ({type(e).__name__}: {str(e).splitlines()[0][:200]})"
        ) from None
    if isinstance(obj, dict) and "model" in obj and isinstance(obj["model"], dict):
        obj = obj["model"]  # a trainer checkpoint that embeds the model state
    elif isinstance(obj, dict) and "state_dict" in obj and isinstance(obj["state_dict"], dict):
        obj = obj["state_dict"]
    if not isinstance(obj, dict):
        raise CheckpointError(f"{path}: expected a state dict, found {type(obj).__name__}")
    config = None
    if CONFIG_KEY in obj:
        config = json.loads(obj[CONFIG_KEY])
    sd = {}
    for k, v in obj.items():
        if k == CONFIG_KEY:
            continue
        if not isinstance(v, torch.Tensor):
            raise CheckpointError(f"{path}: entry {k!r} is not a tensor")
        sd[k[len("module.") :] if k.startswith("module.") else k] = v
    return sd, config


def infer_config(sd: dict[str, torch.Tensor], where: str = "checkpoint") -> ModelConfig:
    """The architecture an official state dict implies (fused vitl/vitb/vits, or RAFT-Stereo)."""
    if "update_block.gru08.convz.weight" not in sd or "fnet.conv1.weight" not in sd:
        raise CheckpointError(f"{where}: not a RAFT-Stereo / fused stereo state dict (no update_block/fnet keys)")
    key = "cnet.depth_anything.pretrained.cls_token"
    if key not in sd:
        return ModelConfig(mono_encoder=None)
    dim = sd[key].shape[-1]
    for name, (d, *_rest) in VIT_CONFIGS.items():
        if d == dim:
            return ModelConfig(mono_encoder=name, global_fusion="refinement.mask.0.weight" in sd)
    raise CheckpointError(f"{where}: unknown DepthAnything width {dim}")


def _report(model_sd: dict, sd: dict, where: str) -> list[str]:
    missing = [k for k in model_sd if k not in sd]
    unexpected = [k for k in sd if k not in model_sd]
    shapes = [
        f"{k}: checkpoint {tuple(sd[k].shape)} vs model {tuple(model_sd[k].shape)}"
        for k in model_sd
        if k in sd and sd[k].shape != model_sd[k].shape
    ]
    lines = []
    for title, items in (("missing", missing), ("unexpected", unexpected), ("mis-shaped", shapes)):
        if items:
            shown = ", ".join(items[:8]) + (f", ... ({len(items)} in all)" if len(items) > 8 else "")
            lines.append(f"{len(items)} {title}: {shown}")
    return lines


def load_weights(model: torch.nn.Module, sd: dict[str, torch.Tensor], where: str, strict: bool = True, assign: bool = False) -> list[str]:
    """Load with a readable report. The fixed LBP kernel is rebuilt from the offsets, never read. `assign`: the
    file's tensors become the parameters (no copy; only for a model no optimizer holds yet)."""
    sd = {k: v for k, v in sd.items() if k != LBP_KEY}
    model_sd = {k: v for k, v in model.state_dict().items() if k != LBP_KEY}
    problems = _report(model_sd, sd, where)
    if problems and strict:
        raise CheckpointError(f"{where} does not fit the model: " + "; ".join(problems))
    usable = {k: v for k, v in sd.items() if k in model_sd and v.shape == model_sd[k].shape and v.dtype == model_sd[k].dtype}
    model.load_state_dict(usable, strict=False, assign=assign)
    if isinstance(model, StereoModel) and model.cfg.fused:
        model.lbp_encoder.reset_kernel(model.cfg.lbp_offsets)
    return problems


def load_depth_anything(model: StereoModel, path: str | os.PathLike, strict: bool = True) -> list[str]:
    """A DepthAnything V2 release file (`pretrained.*`, `depth_head.*`) into the mono encoder."""
    if not model.cfg.fused:
        raise CheckpointError(f"{path}: the RAFT-Stereo baseline has no monocular encoder")
    sd, _ = read_state_dict(path)
    if not any(k.startswith("pretrained.") for k in sd):
        raise CheckpointError(f"{path}: not a DepthAnything V2 file (no 'pretrained.*' keys)")
    return load_weights(model.cnet.depth_anything, sd, str(path), strict)


def _stored_config(stored: dict, where: str) -> tuple[ModelConfig, Iterations]:
    from clearstereo.schema import from_dict

    if "architecture" not in stored:  # clearstereo 0.1: a flat ModelConfig with run options mixed in
        arch = {k: v for k, v in stored.items() if k not in _LEGACY_RUN_FIELDS}
        return from_dict(ModelConfig, arch, f"{where}: model config"), Iterations(valid=int(stored.get("iters", Iterations.valid)))
    return (
        from_dict(ModelConfig, stored["architecture"], f"{where}: model config"),
        from_dict(Iterations, stored.get("iterations", {}), f"{where}: iterations"),
    )


def load_model(path: str | os.PathLike, cfg: ModelConfig | None = None, strict: bool = True, run: RunOptions | None = None) -> StereoModel:
    """A model built from the checkpoint's own architecture (ours), or from its keys (official: trained with
    22 and validated with 32 iterations), then loaded. `run` sets how it runs; nothing of it is read from the file."""
    sd, stored = read_state_dict(path)
    iterations = Iterations()
    if stored:
        own, iterations = _stored_config(stored, str(path))
    else:
        own = infer_config(sd, str(path))
    if cfg is not None:
        _same_architecture(own, cfg, str(path), compare=None if stored else ("mono_encoder", "global_fusion"))
    model = StereoModel(cfg or own, run, iterations)
    # assigned, not copied: the file's (mapped) tensors become the parameters and the built ones are freed, so
    # the weights are never held twice (a model just built: no optimizer holds its parameters yet)
    load_weights(model, sd, str(path), strict, assign=True)
    return model


def architecture_name(cfg: ModelConfig) -> str:
    return f"fused {cfg.mono_encoder}" + ("" if cfg.global_fusion else " without global fusion") if cfg.fused else "RAFT-Stereo"


def _same_architecture(own: ModelConfig, wanted: ModelConfig, where: str, compare: tuple[str, ...] | None) -> None:
    """One line when a checkpoint's architecture is not the one the config asks for (`compare`: the fields an
    official file's keys tell; None: every field)."""
    names = compare or [f.name for f in dataclasses.fields(ModelConfig)]
    diff = [n for n in names if getattr(own, n) != getattr(wanted, n)]
    if diff:
        detail = ", ".join(f"{n} {getattr(own, n)!r} vs {getattr(wanted, n)!r}" for n in diff[:3])
        raise CheckpointError(
            f"{where}: a {architecture_name(own)} checkpoint, the config asks for {architecture_name(wanted)} ({detail}): "
            "set model.* to the checkpoint's or start from another one"
        )


def save_model(model: StereoModel, path: str | os.PathLike) -> None:
    """Official layout (`module.` keys, loadable by the official code) plus our architecture and iteration
    counts; written atomically."""
    from clearstereo.schema import to_dict

    path = Path(path)
    state = {f"module.{k}": v for k, v in model.state_dict().items()}
    state[CONFIG_KEY] = json.dumps({"architecture": to_dict(model.cfg), "iterations": to_dict(model.iterations)})
    atomic_write(path, lambda tmp: torch.save(state, tmp))
