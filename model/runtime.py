"""How a command runs the network: PyTorch present, the device, the checkpoint with this run's options, and the
flags predict and evaluate share for it. Library code for the subcommands (torch is imported on use only)."""

from __future__ import annotations

import logging

from clearstereo.errors import UserError

log = logging.getLogger("clearstereo")


def require_torch() -> None:
    """The commands that run a network say how to get PyTorch instead of failing on the import."""
    try:
        import torch  # noqa: F401
    except ImportError as e:
        raise UserError(
            f"PyTorch is not installed ({e}): pip install torch (the CPU build or a CUDA build, see docs/model.md), "
            "then pip install -e '.[train]'"
        ) from None


def pick_device(name: str):
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {name}: no CUDA device is available here (use cpu or auto)")
    try:
        return torch.device(name)
    except RuntimeError:
        raise UserError(f"--device {name!r}: expected auto, cpu, cuda or cuda:N") from None


def load_for_inference(args):
    """The checkpoint's model with this command's run options, in eval mode on the chosen device; its iterations."""
    import torch

    from clearstereo.model.checkpoint import load_depth_anything, load_model
    from clearstereo.model.config import RunOptions
    from clearstereo.model.inference import fold_batchnorm

    if args.iters is not None and args.iters < 1:
        raise UserError(f"--iters: expected >= 1, got {args.iters}")
    if args.threads is not None:
        if args.threads < 1:
            raise UserError(f"--threads: expected >= 1, got {args.threads}")
        torch.set_num_threads(args.threads)
    device = pick_device(args.device)
    run = RunOptions(
        corr_implementation=args.corr,
        mixed_precision=args.amp != "none",
        amp_dtype="float16" if args.amp == "fp16" else "bfloat16",
        channels_last_encoders=args.channels_last,
        compile=args.compile,
    )
    model = load_model(args.checkpoint, run=run)
    if getattr(args, "mono_weights", None):
        load_depth_anything(model, args.mono_weights)
    iters = args.iters or model.iterations.valid
    model.configure(iters=iters)
    log.info(
        "%s: %d iterations (%s), correlation %s, %s",
        args.checkpoint,
        iters,
        "--iters" if args.iters else "the checkpoint's validation iterations",
        args.corr,
        "fp32" if args.amp == "none" else f"{args.amp} autocast",
    )
    model = model.to(device).eval()
    return (fold_batchnorm(model) if args.fold_bn else model), iters, device


def add_run_options(p) -> None:
    """Flags shared by predict and evaluate: how the network runs (never read from the checkpoint)."""
    p.add_argument("--iters", type=int, help="GRU iterations (default: the checkpoint's validation iterations, 32 for official ones)")
    p.add_argument("--corr", choices=["reg", "alt"], default="reg", help="correlation implementation (alt: same values, bounded memory)")
    p.add_argument("--amp", choices=["none", "bf16", "fp16"], default="none", help="autocast the networks (faster, not equal to fp32)")
    p.add_argument(
        "--channels-last", action="store_true", help="run the encoders in NHWC (faster on CPU, off the official output by ~0.01 px)"
    )
    p.add_argument(
        "--compile", action="store_true", help="torch.compile the GRU update and the global fusion (compiles on the first image)"
    )
    p.add_argument("--fold-bn", action="store_true", help="fold batch norms into convolutions (same outputs; measure before use)")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N")
    p.add_argument("--threads", type=int, help="CPU threads (default: torch's)")
