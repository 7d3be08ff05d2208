"""`clearstereo train` and `clearstereo evaluate`."""
from __future__ import annotations

import json
import logging
import sys

from cli.errors import UserError

log = logging.getLogger("clearstereo")


def cmd_train(args) -> int:
    from model.checkpoint import CheckpointError
    from training.config import load_train_config
    from training.datasets import LayoutError, SampleError
    from training.trainer import TrainingError, train

    if not args.config and not args.data:
        raise UserError("give --config FILE.yaml (see configs/) and/or --data KIND=PATH")
    flags = {"steps": args.steps, "init": args.init, "mono_weights": args.mono_weights, "stage": args.stage, "seed": args.seed}
    if args.data:
        flags["data"] = args.data
    if args.val:
        flags["val"] = args.val
    cfg = load_train_config(args.config, args.set, **flags)
    try:
        summary = train(cfg, args.out, resume=args.resume, progress=not args.quiet)
    except (LayoutError, SampleError, CheckpointError) as e:
        raise UserError(str(e)) from None
    except TrainingError as e:
        print(f"clearstereo: training stopped: {e}", file=sys.stderr)
        return 1
    log.info("done: %s", json.dumps(summary))
    return 0


def cmd_evaluate(args) -> int:
    from pathlib import Path

    import torch

    from model.checkpoint import CheckpointError, load_model
    from model.inference import fold_batchnorm
    from training.data import parse_spec
    from training.datasets import LayoutError, SampleError
    from training.evaluate import EvalSet, markdown_table, write_results

    if args.threads:
        torch.set_num_threads(args.threads)
    try:
        model = load_model(args.checkpoint)
    except CheckpointError as e:
        raise UserError(str(e)) from None
    device = torch.device("cuda" if args.device == "auto" and torch.cuda.is_available() else ("cpu" if args.device == "auto" else args.device))
    model = fold_batchnorm(model.to(device).eval())
    results = []
    try:
        for spec_text in args.dataset:
            spec = parse_spec(spec_text, "--dataset")
            es = EvalSet(spec, iters=args.iters, resolution=args.resolution, limit=args.limit, save_dir=args.save_predictions)
            results.append(es.run(model, device, progress=not args.quiet))
    except (LayoutError, SampleError, ValueError) as e:
        raise UserError(str(e)) from None
    print(markdown_table(results))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        write_results(results, args.out)
    return 0


def add_parsers(sub) -> None:
    t = sub.add_parser("train", help="fine-tune a stereo model on a mixture of datasets")
    t.add_argument("--config", help="training YAML (configs/*.yaml)")
    t.add_argument("--data", nargs="+", metavar="KIND=PATH[:WEIGHT]", help="e.g. sceneflow=/data/sf:1.0 clearstereo=out/glass:0.5")
    t.add_argument("--val", nargs="+", metavar="KIND=PATH", help="held-out datasets for validation")
    t.add_argument("--out", required=True, help="run folder (checkpoints, train.jsonl, tb/)")
    t.add_argument("--steps", type=int)
    t.add_argument("--stage", choices=["ilf", "registration", "fusion", "end-to-end"])
    t.add_argument("--init", help="official .pth or clearstereo checkpoint to start from")
    t.add_argument("--mono-weights", help="DepthAnything V2 weights file")
    t.add_argument("--seed", type=int)
    t.add_argument("--resume", action="store_true", help="continue the run in --out where it stopped")
    t.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override any config field, e.g. lr=1e-4 model.iters=16")
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(fn=cmd_train)

    e = sub.add_parser("evaluate", help="paper-protocol metrics on Booster, Middlebury, ETH3D, KITTI, SceneFlow, clearstereo")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--dataset", nargs="+", required=True, metavar="KIND=PATH", help="booster=Booster/train/balanced middlebury=MiddEval3/trainingH ...")
    e.add_argument("--resolution", choices=["full", "half", "quarter"], help="default: quarter for booster, else full")
    e.add_argument("--iters", type=int, default=32)
    e.add_argument("--limit", type=int, help="only the first N images")
    e.add_argument("--save-predictions", help="folder for positive-disparity PFM files named after each image")
    e.add_argument("--out", help="results JSON (every number and the per-image values)")
    e.add_argument("--device", default="auto")
    e.add_argument("--threads", type=int)
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(fn=cmd_evaluate)
