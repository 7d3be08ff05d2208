"""What a training run reports each step: train.jsonl every `log_every` steps, TensorBoard scalars and images,
and the progress bar's figures (RAFT-Stereo's Logger, with a file beside it)."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import torch

from clearstereo.training.metrics import TRAIN_THRESHOLDS

log = logging.getLogger("clearstereo.train")
SCALARS = ("loss", "epe", *(f"bad{t}" for t in TRAIN_THRESHOLDS), "lr", "step_time", "data_time")  # of each step, to TensorBoard


def _tb_writer(out: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # pragma: no cover - tensorboard is a dependency of the train extra
        log.warning("tensorboard is not installed: no TensorBoard files (pip install tensorboard)")
        return None
    return SummaryWriter(str(out / "tb"))


def _error_image(pred: torch.Tensor, disp: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    err = ((-pred - disp).abs() * valid).clamp(max=8.0) / 8.0
    return err.expand(3, -1, -1)


def _disp_image(d: torch.Tensor, hi: float) -> torch.Tensor:
    return (d / max(hi, 1e-3)).clamp(0, 1).expand(3, -1, -1)


class Logger:
    """Rank 0's record of the run; other ranks make none."""

    def __init__(self, out: Path, log_every: int, image_every: int, main: bool):
        self.out, self.log_every, self.image_every = out, log_every, image_every
        self.writer = _tb_writer(out) if main else None

    def step(self, step: int, record: dict, batch: dict, pred: torch.Tensor) -> None:
        if step % self.log_every == 0:
            with open(self.out / "train.jsonl", "a") as f:
                f.write(json.dumps(record) + "\n")
        if self.writer is None:
            return
        for k in SCALARS:
            self.writer.add_scalar(f"train/{k}", record[k], step)
        if step % self.image_every == 0 or step == 1:
            disp, pred = batch["disp"][0], pred[0].detach().float()
            hi = float(disp.max())
            self.writer.add_image("train/left", batch["left"][0] / 255.0, step)
            self.writer.add_image("train/prediction", _disp_image(-pred, hi), step)
            self.writer.add_image("train/ground_truth", _disp_image(disp, hi), step)
            self.writer.add_image("train/error", _error_image(pred, disp, batch["valid"][0]), step)

    def validation(self, step: int, results: dict) -> None:
        if self.writer is not None:
            for k, v in results.items():
                self.writer.add_scalar(f"val/{k}", v, step)
        with open(self.out / "val.jsonl", "a") as f:
            f.write(json.dumps({"step": step, **results}) + "\n")
        log.info("validation at step %d: %s", step, json.dumps(results))

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
