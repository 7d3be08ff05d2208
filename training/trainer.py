"""The training loop: short, with checkpointing, logging and validation beside it.

RUN_DIR/
  config.json                 the full TrainConfig of the run
  train.jsonl                 one JSON object per logged step (step, loss, epe, bad1/3/5 (metrics.TRAIN_THRESHOLDS), lr, step_time, data_time)
  val.jsonl                   one JSON object per validation (step and each set's metrics)
  checkpoints/model_XXXXXXX.pth   model weights in the official layout (module. keys) + our config
  checkpoints/trainer_state.pt    optimizer, scheduler, scaler, step, RNG states, data position
  tb/                         TensorBoard scalars and images
Checkpoint files are written to a temporary name and renamed, the model before the state that points to it,
so a kill at any moment leaves a consistent pair and `--resume` continues from it.
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from pathlib import Path

import torch
import torch.distributed as dist

from clearstereo.errors import UserError
from clearstereo.fileio import atomic_write, write_json
from clearstereo.model.checkpoint import load_depth_anything, load_model, load_weights, read_state_dict, save_model
from clearstereo.model.config import Iterations, RunOptions
from clearstereo.model.stereo import StereoModel
from clearstereo.schema import to_dict
from clearstereo.training.config import STAGE_OUTPUTS, TrainConfig
from clearstereo.training.logger import Logger
from clearstereo.training.loss import sequence_loss
from clearstereo.training.mix import MixtureStream, PositionSampler, parse_spec
from clearstereo.training.run_folder import check_run_folder, prepare_run_folder, truncate_log

log = logging.getLogger("clearstereo.train")


class TrainingError(RuntimeError):
    """Training cannot go on (non-finite loss, ...); the message says where the state was saved."""


def trainable_parameters(model: StereoModel, stage: str, train_mono: bool = False) -> list[str]:
    """Names of the parameters a stage updates; everything else gets requires_grad=False."""
    names = []
    for name, _ in model.named_parameters():
        if name == "lbp_encoder.lbp_conv.weight":
            continue  # a constant
        is_mono = name.startswith("cnet.depth_anything.")
        is_gf = name.startswith("refinement.")
        if stage == "ilf":
            ok = not is_mono and not is_gf
        elif stage == "registration":
            ok = name.startswith("refinement.mono_params_estimate.")
        elif stage == "fusion":
            ok = is_gf
        else:
            ok = not is_mono or train_mono
        if ok:
            names.append(name)
    return names


def freeze_bn(model: torch.nn.Module) -> None:
    """Batch norm stays in eval mode while training, as in the official recipe (SyncBN too)."""
    for m in model.modules():
        if isinstance(m, torch.nn.modules.batchnorm._BatchNorm):
            m.eval()


class _Dist:
    def __init__(self, device: str = "auto"):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        if device == "cuda" and not torch.cuda.is_available():
            raise UserError("--device cuda: no CUDA device is available here (use cpu or auto)")
        cuda = device == "cuda" or (device == "auto" and torch.cuda.is_available())
        if self.world > 1 and not dist.is_initialized():
            dist.init_process_group(backend="nccl" if cuda else "gloo")
        self.device = torch.device(f"cuda:{self.local_rank}" if cuda else "cpu")
        if self.device.type == "cuda":
            torch.cuda.set_device(self.device)

    @property
    def main(self) -> bool:
        return self.rank == 0


def build_model(cfg: TrainConfig) -> StereoModel:
    # AMP is the model's own autocast (networks in bf16/fp16; correlation, guidance and fusion in float32).
    run = RunOptions(
        iters=cfg.valid_iters,
        corr_implementation=cfg.corr_implementation,
        mixed_precision=cfg.amp != "none",
        amp_dtype="float16" if cfg.amp == "fp16" else "bfloat16",
        channels_last_encoders=cfg.channels_last_encoders,
        checkpoint_updates=cfg.checkpoint_updates,
        train_outputs=STAGE_OUTPUTS[cfg.stage],
        compile=cfg.compile,
    )
    model = load_model(cfg.init, cfg=cfg.model, run=run) if cfg.init else StereoModel(cfg.model, run)
    model.iterations = Iterations(train=cfg.train_iters, valid=cfg.valid_iters)
    if cfg.mono_weights:
        load_depth_anything(model, cfg.mono_weights)
    return model


def fetch_optimizer(cfg: TrainConfig, params: list) -> tuple:
    """AdamW with the official one-cycle schedule (linear, 1 % warm-up, 100 steps of slack)."""
    optimizer = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay, eps=1e-8)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(
        optimizer, cfg.lr, total_steps=cfg.steps + 100, pct_start=0.01, cycle_momentum=False, anneal_strategy="linear"
    )
    return optimizer, scheduler


class _State:
    """What a checkpoint holds and a resume restores: the model, optimizer, schedule, scaler, RNG states."""

    def __init__(self, cfg: TrainConfig, env: _Dist, ckpt_dir: Path, model: StereoModel, optimizer, scheduler, scaler):
        self.cfg, self.env, self.dir = cfg, env, ckpt_dir
        self.model, self.optimizer, self.scheduler, self.scaler = model, optimizer, scheduler, scaler
        self.path = ckpt_dir / "trainer_state.pt"

    def save(self, step: int) -> None:
        """Called by every rank at the same steps (it gathers the ranks' RNG states); rank 0 writes."""
        env = self.env
        rng_cpu = [torch.get_rng_state()]
        if env.world > 1:
            rng_cpu = [None] * env.world
            dist.all_gather_object(rng_cpu, torch.get_rng_state())
        if not env.main:
            return
        name = f"model_{step:07d}.pth"
        save_model(self.model, self.dir / name)  # the model first: the state below refers to it
        state = {
            "step": step,
            "model_file": name,
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "scaler": self.scaler.state_dict(),
            "rng_cpu": rng_cpu,
            "rng_cuda": [torch.cuda.get_rng_state()] if torch.cuda.is_available() else [],
            "config": json.dumps(to_dict(self.cfg)),
        }
        atomic_write(self.path, lambda tmp: torch.save(state, tmp))

    def resume(self) -> int:
        """Restore the last saved state; returns its step."""
        rank = self.env.rank
        state = torch.load(self.path, map_location="cpu", weights_only=True)
        sd, _ = read_state_dict(self.dir / state["model_file"])
        load_weights(self.model, sd, state["model_file"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        self.scaler.load_state_dict(state["scaler"])
        torch.set_rng_state(state["rng_cpu"][rank] if rank < len(state["rng_cpu"]) else state["rng_cpu"][0])
        if torch.cuda.is_available() and state.get("rng_cuda"):
            torch.cuda.set_rng_state(state["rng_cuda"][min(rank, len(state["rng_cuda"]) - 1)])
        log.info("resumed from %s at step %d", state["model_file"], int(state["step"]))
        return int(state["step"])


def _loader(cfg: TrainConfig, stream: MixtureStream, start: int, env: _Dist):
    return torch.utils.data.DataLoader(
        stream,
        batch_size=cfg.batch_size,
        sampler=PositionSampler(start, env.rank, env.world, cfg.batch_size, cfg.steps),
        num_workers=cfg.num_workers,
        pin_memory=env.device.type == "cuda",
        persistent_workers=False,
        multiprocessing_context="spawn" if cfg.num_workers else None,
        generator=torch.Generator().manual_seed(cfg.seed),
    )  # leaves the global RNG (Beta sampling) alone


def _model_for(cfg: TrainConfig, env: _Dist, resume: bool) -> tuple[StereoModel, list]:
    """The model on its device with only the stage's parameters trainable; (model, those parameters)."""
    model = build_model(cfg).to(env.device)
    if cfg.model.fused and not cfg.init and not cfg.mono_weights and not resume:
        log.warning(
            "the DepthAnything V2 encoder starts from random weights: give --init (an official checkpoint) or "
            "--mono-weights depth_anything_v2_%s.pth (see docs/model.md) to start from the released ones",
            cfg.model.mono_encoder,
        )
    names = set(trainable_parameters(model, cfg.stage, cfg.train_mono))
    for name, p in model.named_parameters():
        p.requires_grad_(name in names)
    return model, [p for n, p in model.named_parameters() if n in names]


def _step(cfg: TrainConfig, env: _Dist, wrapped, batch: dict, state: _State, params: list, step: int) -> tuple[dict, torch.Tensor]:
    """One optimisation step on a batch already on the device: (the loss and metrics, the last prediction).
    A non-finite loss on any rank saves the state and stops every rank."""
    preds = wrapped(batch["left"], batch["right"], iters=cfg.train_iters)
    loss, stats = sequence_loss(preds, batch["disp"], batch["valid"], cfg.gamma)
    bad = torch.tensor(0.0 if torch.isfinite(loss) else 1.0, device=env.device)
    if env.world > 1:
        dist.all_reduce(bad)  # every rank stops together, or none does
    if bad > 0:
        state.save(step)
        raise TrainingError(f"non-finite loss ({float(loss)}) at step {step}; state saved to {state.path} (model_{step:07d}.pth)")
    state.optimizer.zero_grad(set_to_none=True)
    state.scaler.scale(loss).backward()
    state.scaler.unscale_(state.optimizer)
    torch.nn.utils.clip_grad_norm_(params, cfg.grad_clip)
    state.scaler.step(state.optimizer)
    state.scaler.update()
    state.scheduler.step()
    return {"loss": loss.item(), **stats}, preds[-1]


def _prepare(cfg: TrainConfig, env: _Dist, out: Path, resume: bool, overwrite: bool):
    """Everything checked before anything is written (run folder, data, validation sets, weights), then the
    run folder, the model, optimizer and state (resumed when asked): (stream, validator, params, state, start)."""
    held = check_run_folder(out, resume, overwrite) if env.main else []
    stream = MixtureStream([parse_spec(s) for s in cfg.data], cfg.augment, cfg.seed, cfg.skip_bad)
    val = _Validator(cfg, env.device) if cfg.val and env.main else None
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    if cfg.deterministic:
        torch.use_deterministic_algorithms(True)
    torch.manual_seed(cfg.seed + env.rank)
    model, params = _model_for(cfg, env, resume)
    if env.main:
        prepare_run_folder(out, held, overwrite)
        for line in stream.summary:
            log.info("%s", line)
    optimizer, scheduler = fetch_optimizer(cfg, params)
    scaler = torch.amp.GradScaler(env.device.type, enabled=cfg.amp == "fp16")
    state = _State(cfg, env, out / "checkpoints", model, optimizer, scheduler, scaler)
    start = state.resume() if resume else 0
    if env.main:
        write_json(out / "config.json", to_dict(cfg))
        truncate_log(out / "train.jsonl", start)
    return stream, val, params, state, start


def train(cfg: TrainConfig, out: str | Path, resume: bool = False, progress: bool = True, overwrite: bool = False) -> dict:
    from tqdm import tqdm

    env = _Dist(cfg.device)
    out = Path(out)
    stream, val, params, state, start = _prepare(cfg, env, out, resume, overwrite)
    model, scheduler = state.model, state.scheduler
    wrapped = model
    if env.world > 1:
        wrapped = torch.nn.parallel.DistributedDataParallel(model, device_ids=[env.device.index] if env.device.type == "cuda" else None)
    logger = Logger(out, cfg.log_every, cfg.image_every, env.main)
    wrapped.train()
    freeze_bn(model)
    skipped, step = 0, start
    t_data = time.perf_counter()
    bar = tqdm(total=cfg.steps, initial=start, desc="train", unit="step", disable=not (progress and env.main))
    for batch in _loader(cfg, stream, start, env):
        data_time = time.perf_counter() - t_data
        t0 = time.perf_counter()
        skipped += int(batch["skipped"].sum())
        batch = {k: batch[k].to(env.device) for k in ("left", "right", "disp", "valid")}
        stats, pred = _step(cfg, env, wrapped, batch, state, params, step)
        step += 1
        if env.main:
            record = {
                "step": step,
                **stats,
                "lr": scheduler.get_last_lr()[0],
                "step_time": time.perf_counter() - t0,
                "data_time": data_time,
            }
            logger.step(step, record, batch, pred)
            bar.set_postfix(
                loss=f"{stats['loss']:.3f}", epe=f"{stats['epe']:.2f}", step_s=f"{record['step_time']:.2f}", data_s=f"{data_time:.2f}"
            )
        bar.update()
        if step % cfg.checkpoint_every == 0 or step == cfg.steps:
            state.save(step)
        if val is not None and (step % cfg.val_every == 0 or step == cfg.steps):
            logger.validation(step, val(model))
            model.train()
            freeze_bn(model)
        t_data = time.perf_counter()
    bar.close()
    logger.close()
    if skipped:
        log.warning("%d draws landed on unreadable samples and were drawn again (skip_bad: true; the warnings above name them)", skipped)
    if env.world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return {"steps": step, "skipped": skipped, "checkpoint": str(state.dir / f"model_{step:07d}.pth")}


class _Validator:
    """EPE and bad-x on the first `val_samples` of each held-out dataset, at its reader's evaluation resolution
    (its reader's `resolution`: Booster at quarter, as its protocol; the others full)."""

    def __init__(self, cfg: TrainConfig, device: torch.device):
        from clearstereo.training.evaluation.evalset import EvalSet

        self.sets = [EvalSet(parse_spec(s, "--val", weighted=False), limit=cfg.val_samples) for s in cfg.val]
        self.iters = cfg.valid_iters
        self.device = device

    def __call__(self, model: StereoModel) -> dict:
        from clearstereo.training.evaluation.evalset import evaluate_sets

        out = {}
        for s, result in zip(self.sets, evaluate_sets(model, self.sets, self.device, self.iters)):
            summary = result["summary"]
            all_key = next(iter(summary))
            for k, v in summary[all_key].items():
                if k != "images" and not math.isnan(v):
                    out[f"{s.spec.kind}={s.spec.root}/{k}"] = v  # by path: two sets of one kind stay apart
        return out
