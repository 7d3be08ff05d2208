"""The training loop: short, with checkpointing, logging and validation beside it.

RUN_DIR/
  config.json                 the full TrainConfig of the run
  train.jsonl                 one JSON object per logged step (step, loss, epe, bad1/3/5, lr, step_time, data_time)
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
from clearstereo.fileio import atomic_write, atomic_write_text, check_writable_dir, write_json
from clearstereo.model.checkpoint import load_depth_anything, load_model, load_weights, read_state_dict, save_model
from clearstereo.model.config import Iterations, RunOptions
from clearstereo.model.stereo import StereoModel
from clearstereo.schema import to_dict
from clearstereo.training.config import STAGE_OUTPUTS, TrainConfig
from clearstereo.training.data import MixtureStream, PositionSampler, parse_spec
from clearstereo.training.loss import sequence_loss

log = logging.getLogger("clearstereo.train")


class RunFolderError(UserError):
    """--out cannot take this run (holds another, is a file, is not writable)."""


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


def _atomic_torch_save(obj, path: Path) -> None:
    atomic_write(path, lambda tmp: torch.save(obj, tmp))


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


RUN_FILES = ("checkpoints", "train.jsonl", "val.jsonl", "config.json", "tb")
NO_STEP = "(no step taken)"  # marks a held run that never saved a checkpoint: it is replaced, not refused


def check_run_folder(out: Path, resume: bool, overwrite: bool) -> list[str]:
    """Never replace a run silently: a folder holding one is continued (--resume) or replaced (--overwrite).
    Reads only; returns the run files found."""
    if resume and overwrite:
        raise RunFolderError("give either --resume or --overwrite, not both")
    held = [name for name in RUN_FILES if (out / name).exists()]
    if held and not resume and not any((out / "checkpoints").glob("*.pt*")):
        log.info("%s holds a run that never took a step (%s): starting it again", out, ", ".join(held))
        return [*held, NO_STEP]
    if resume and not (out / "checkpoints" / "trainer_state.pt").is_file():
        raise RunFolderError(
            f"--resume: {out / 'checkpoints' / 'trainer_state.pt'} does not exist (nothing to resume; drop --resume to start)"
        )
    if held and not resume and not overwrite:
        raise RunFolderError(
            f"--out {out}: holds a run ({', '.join(held)}); add --resume to continue it, --overwrite to replace it, or choose another --out"
        )
    check_writable_dir(out, "--out")
    return held


def prepare_run_folder(out: Path, held: list[str], overwrite: bool) -> None:
    if overwrite or NO_STEP in held:
        import shutil

        for name in (n for n in held if n != NO_STEP):
            (shutil.rmtree if (out / name).is_dir() else os.remove)(out / name)
    try:
        (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RunFolderError(f"--out {out}: cannot create the run folder ({e.strerror})") from None


def train(cfg: TrainConfig, out: str | Path, resume: bool = False, progress: bool = True, overwrite: bool = False) -> dict:
    from tqdm import tqdm

    env = _Dist(cfg.device)
    out = Path(out)
    ckpt_dir = out / "checkpoints"
    # Everything is checked before anything is written: run folder, data, validation sets, weights.
    held = check_run_folder(out, resume, overwrite) if env.main else []
    stream = MixtureStream([parse_spec(s) for s in cfg.data], cfg.augment, cfg.seed, cfg.skip_bad)
    val = _Validator(cfg, env.device) if cfg.val and env.main else None
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    if cfg.deterministic:
        torch.use_deterministic_algorithms(True)
    torch.manual_seed(cfg.seed + env.rank)

    model = build_model(cfg).to(env.device)
    if cfg.model.fused and not cfg.init and not cfg.mono_weights and not resume:
        log.warning(
            "the DepthAnything V2 encoder starts from random weights: give --init (an official checkpoint) or "
            "--mono-weights depth_anything_v2_%s.pth (see README) to start from the released ones",
            cfg.model.mono_encoder,
        )
    if env.main:
        prepare_run_folder(out, held, overwrite)
        for line in stream.summary:
            log.info("%s", line)
    names = set(trainable_parameters(model, cfg.stage, cfg.train_mono))
    for name, p in model.named_parameters():
        p.requires_grad_(name in names)
    params = [p for n, p in model.named_parameters() if n in names]
    optimizer = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay, eps=1e-8)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(
        optimizer, cfg.lr, total_steps=cfg.steps + 100, pct_start=0.01, cycle_momentum=False, anneal_strategy="linear"
    )
    scaler = torch.amp.GradScaler(env.device.type, enabled=cfg.amp == "fp16")

    start = 0
    state_path = ckpt_dir / "trainer_state.pt"
    if resume:
        state = torch.load(state_path, map_location="cpu", weights_only=True)
        sd, _ = read_state_dict(ckpt_dir / state["model_file"])
        load_weights(model, sd, state["model_file"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        scaler.load_state_dict(state["scaler"])
        torch.set_rng_state(state["rng_cpu"][env.rank] if env.rank < len(state["rng_cpu"]) else state["rng_cpu"][0])
        if torch.cuda.is_available() and state.get("rng_cuda"):
            torch.cuda.set_rng_state(state["rng_cuda"][min(env.rank, len(state["rng_cuda"]) - 1)])
        start = int(state["step"])
        log.info("resumed from %s at step %d", state["model_file"], start)
    if env.main:
        write_json(out / "config.json", to_dict(cfg))
        _truncate_log(out / "train.jsonl", start)

    wrapped = model
    if env.world > 1:
        wrapped = torch.nn.parallel.DistributedDataParallel(model, device_ids=[env.device.index] if env.device.type == "cuda" else None)
    loader = torch.utils.data.DataLoader(
        stream,
        batch_size=cfg.batch_size,
        sampler=PositionSampler(start, env.rank, env.world, cfg.batch_size, cfg.steps),
        num_workers=cfg.num_workers,
        pin_memory=env.device.type == "cuda",
        persistent_workers=False,
        multiprocessing_context="spawn" if cfg.num_workers else None,
        generator=torch.Generator().manual_seed(cfg.seed),
    )  # leaves the global RNG (Beta sampling) alone
    writer = _tb_writer(out) if env.main else None

    def save(step: int) -> None:
        """Called by every rank at the same steps (it gathers the ranks' RNG states); rank 0 writes."""
        rng_cpu = [torch.get_rng_state()]
        if env.world > 1:
            rng_cpu = [None] * env.world
            dist.all_gather_object(rng_cpu, torch.get_rng_state())
        if not env.main:
            return
        name = f"model_{step:07d}.pth"
        save_model(model, ckpt_dir / name)  # the model first: the state below refers to it
        _atomic_torch_save(
            {
                "step": step,
                "model_file": name,
                "optimizer": optimizer.state_dict(),
                "scheduler": scheduler.state_dict(),
                "scaler": scaler.state_dict(),
                "rng_cpu": rng_cpu,
                "rng_cuda": [torch.cuda.get_rng_state()] if torch.cuda.is_available() else [],
                "config": json.dumps(to_dict(cfg)),
            },
            state_path,
        )

    wrapped.train()
    freeze_bn(model)
    skipped = 0
    t_data = time.perf_counter()
    bar = tqdm(total=cfg.steps, initial=start, desc="train", unit="step", disable=not (progress and env.main))
    step = start
    for batch in loader:
        data_time = time.perf_counter() - t_data
        t0 = time.perf_counter()
        left, right = batch["left"].to(env.device), batch["right"].to(env.device)
        disp, valid = batch["disp"].to(env.device), batch["valid"].to(env.device)
        skipped += int(batch["skipped"].sum())
        preds = wrapped(left, right, iters=cfg.train_iters)
        loss, stats = sequence_loss(preds, disp, valid, cfg.gamma)
        bad = torch.tensor(0.0 if torch.isfinite(loss) else 1.0, device=env.device)
        if env.world > 1:
            dist.all_reduce(bad)  # every rank stops together, or none does
        if bad > 0:
            save(step)
            raise TrainingError(f"non-finite loss ({float(loss)}) at step {step}; state saved to {state_path} (model_{step:07d}.pth)")
        optimizer.zero_grad(set_to_none=True)
        scaler.scale(loss).backward()
        scaler.unscale_(optimizer)
        torch.nn.utils.clip_grad_norm_(params, cfg.grad_clip)
        scaler.step(optimizer)
        scaler.update()
        scheduler.step()
        step += 1
        step_time = time.perf_counter() - t0
        if env.main:
            record = {
                "step": step,
                "loss": loss.item(),
                **stats,
                "lr": scheduler.get_last_lr()[0],
                "step_time": step_time,
                "data_time": data_time,
            }
            if step % cfg.log_every == 0:
                with open(out / "train.jsonl", "a") as f:
                    f.write(json.dumps(record) + "\n")
            if writer is not None:
                for k in ("loss", "epe", "bad1", "bad3", "lr", "step_time", "data_time"):
                    writer.add_scalar(f"train/{k}", record[k], step)
                if step % cfg.image_every == 0 or step == 1:
                    hi = float(disp[0].max())
                    writer.add_image("train/left", left[0] / 255.0, step)
                    writer.add_image("train/prediction", _disp_image(-preds[-1][0].detach().float(), hi), step)
                    writer.add_image("train/ground_truth", _disp_image(disp[0], hi), step)
                    writer.add_image("train/error", _error_image(preds[-1][0].detach().float(), disp[0], valid[0]), step)
            bar.set_postfix(loss=f"{record['loss']:.3f}", epe=f"{stats['epe']:.2f}", step_s=f"{step_time:.2f}", data_s=f"{data_time:.2f}")
        bar.update()
        if step % cfg.checkpoint_every == 0 or step == cfg.steps:
            save(step)
        if val is not None and (step % cfg.val_every == 0 or step == cfg.steps):
            results = val(model)
            model.train()
            freeze_bn(model)
            for k, v in results.items():
                if writer is not None:
                    writer.add_scalar(f"val/{k}", v, step)
            with open(out / "val.jsonl", "a") as f:
                f.write(json.dumps({"step": step, **results}) + "\n")
            log.info("validation at step %d: %s", step, json.dumps(results))
        t_data = time.perf_counter()
    bar.close()
    if writer is not None:
        writer.close()
    if skipped:
        log.warning("skipped %d bad samples (skip_bad: true)", skipped)
    if env.world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return {"steps": step, "skipped": skipped, "checkpoint": str(ckpt_dir / f"model_{step:07d}.pth")}


def _truncate_log(path: Path, step: int) -> None:
    """On resume, drop log lines past the resumed step so the log reads as one run."""
    if not path.exists():
        return
    keep = [line for line in path.read_text().splitlines() if line.strip() and json.loads(line)["step"] <= step]
    atomic_write_text(path, "".join(line + "\n" for line in keep))


class _Validator:
    """EPE and bad-x on the first `val_samples` of each held-out dataset, at full resolution."""

    def __init__(self, cfg: TrainConfig, device: torch.device):
        from clearstereo.training.evaluate import EvalSet

        self.sets = [EvalSet(parse_spec(s, "--val"), iters=cfg.valid_iters, limit=cfg.val_samples) for s in cfg.val]
        self.device = device

    @torch.no_grad()
    def __call__(self, model: StereoModel) -> dict:
        model.eval()
        out = {}
        for s in self.sets:
            summary = s.run(model, self.device)["summary"]
            all_key = next(iter(summary))
            for k, v in summary[all_key].items():
                if k != "images" and not math.isnan(v):
                    out[f"{s.spec.kind}={s.spec.root}/{k}"] = v  # by path: two sets of one kind stay apart
        return out
