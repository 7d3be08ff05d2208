"""`clearstereo train`, `clearstereo evaluate` and `clearstereo compare`."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

from clearstereo.errors import UserError

log = logging.getLogger("clearstereo")


def cmd_train(args) -> int:
    import time

    from clearstereo.model.runtime import require_torch

    require_torch()
    from clearstereo.training.config import load_train_config
    from clearstereo.training.trainer import TrainingError, train

    if not args.config and not args.data:
        raise UserError("give --config FILE.yaml (see configs/) and/or --data KIND=PATH")
    flags = {"steps": args.steps, "init": args.init, "mono_weights": args.mono_weights, "stage": args.stage, "seed": args.seed}
    flags |= {"device": args.device, "amp": args.amp, "compile": args.compile or None}
    if args.data:
        flags["data"] = args.data
    if args.val:
        flags["val"] = args.val
    cfg = load_train_config(args.config, args.set, **flags)
    t0 = time.perf_counter()
    try:
        summary = train(cfg, args.out, resume=args.resume, progress=not args.quiet, overwrite=args.overwrite)
    except TrainingError as e:
        print(f"clearstereo: training stopped: {e}", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - t0
    log.debug("summary: %s", json.dumps(summary))
    log.info(
        "done: step %d of %d in %.1f s%s; last checkpoint %s",
        summary["steps"],
        cfg.steps,
        seconds,
        f", {summary['skipped']} unreadable samples skipped" if summary["skipped"] else "",
        summary["checkpoint"],
    )
    return 0


def cmd_evaluate(args) -> int:
    from clearstereo.model.runtime import require_torch

    require_torch()
    from clearstereo.fileio import check_writable_dir, check_writable_file
    from clearstereo.model.runtime import load_for_inference
    from clearstereo.training.evaluation.evalset import EvalSet, evaluate_sets
    from clearstereo.training.evaluation.tables import markdown_table, write_results
    from clearstereo.training.mix import parse_spec

    if args.limit is not None and args.limit < 1:
        raise UserError(f"--limit: expected >= 1, got {args.limit}")
    specs = [parse_spec(text, "--dataset", weighted=False) for text in args.dataset]
    # Outputs are checked before the (long) evaluation, so its results cannot be lost at the end.
    if args.out:
        check_writable_file(args.out, "--out")
        if Path(args.out).suffix.lower() != ".json":
            raise UserError(f"--out {args.out}: the results are written as JSON: give a name ending in .json")
    if args.save_predictions:
        check_writable_dir(args.save_predictions, "--save-predictions")
    sets = [EvalSet(spec, resolution=args.resolution, limit=args.limit, save_dir=args.save_predictions) for spec in specs]
    for es in sets:
        es.open()  # every dataset is checked before the model is loaded
    model, iters, device = load_for_inference(args)
    results = evaluate_sets(model, sets, device, iters, progress=not args.quiet)
    print(markdown_table(results))
    if args.out:
        write_results(results, args.out, {f"{spec.kind}={spec.root}": spec.root for spec in specs})
    return 0


def cmd_compare(args) -> int:
    from clearstereo.fileio import check_writable_dir, read_json
    from clearstereo.training.evaluation.charts import compare_charts
    from clearstereo.training.evaluation.tables import compare_table

    names = args.names or [Path(f).stem for f in args.results]
    if len(names) != len(args.results) or len(set(names)) != len(names):
        raise UserError(f"--names: expected {len(args.results)} distinct names, one per results file (got {names})")
    runs = {}
    for name, f in zip(names, args.results):
        try:
            data = read_json(f)
        except ValueError as e:
            raise UserError(str(e)) from None
        if not isinstance(data, dict) or not isinstance(data.get("results"), list):
            raise UserError(f"{f}: not a results file of clearstereo evaluate (no 'results' list)")
        runs[name] = data["results"]
    if args.out:
        check_writable_dir(args.out, "--out")
    try:  # every metric and region is checked before anything is printed or written
        tables = [(metric, *compare_table(runs, metric, args.regions)) for metric in args.metric]
    except ValueError as e:
        raise UserError(str(e)) from None
    for metric, table, data in tables:
        print(table)
        if args.out:
            Path(args.out).mkdir(parents=True, exist_ok=True)
            for chart in compare_charts(data, metric, Path(args.out), list(runs)):
                log.info("wrote %s", chart)
    return 0


def add_parsers(sub, formatter) -> None:
    from clearstereo.cliargs import add_set_option
    from clearstereo.model.runtime import add_run_options

    t = sub.add_parser("train", formatter_class=formatter, help="fine-tune a stereo model on a mixture of datasets")
    t.add_argument("--config", help="training YAML (configs/*.yaml; default: none, TrainConfig as it is)")
    t.add_argument(
        "--data",
        nargs="+",
        metavar="KIND=PATH[:WEIGHT]",
        help="e.g. sceneflow=/data/sf:1.0 clearstereo=out/glass:0.5 (default: the config's)",
    )
    t.add_argument("--val", nargs="+", metavar="KIND=PATH", help="held-out datasets for validation (default: the config's, else none)")
    t.add_argument("--out", required=True, help="run folder (checkpoints, train.jsonl, tb/)")
    t.add_argument("--steps", type=int, help="optimizer steps (default: the config's)")
    t.add_argument("--stage", choices=["ilf", "registration", "fusion", "end-to-end"], help="what to train (default: the config's)")
    t.add_argument("--init", help="official .pth or clearstereo checkpoint to start from (default: the config's, else random weights)")
    t.add_argument("--mono-weights", help="DepthAnything V2 weights file (default: the config's, else none)")
    t.add_argument("--seed", type=int, help="run seed (default: the config's)")
    t.add_argument(
        "--device", choices=["auto", "cpu", "cuda"], help="where to train (default: the config's, else auto: a GPU when there is one)"
    )
    t.add_argument("--amp", choices=["none", "bf16", "fp16"], help="autocast the networks (default: the config's, else none)")
    t.add_argument("--compile", action="store_true", help="torch.compile the GRU update and the global fusion (default: the config's)")
    t.add_argument("--resume", action="store_true", help="continue the run in --out where it stopped")
    t.add_argument("--overwrite", action="store_true", help="replace the run that --out holds (its checkpoints and logs are deleted)")
    add_set_option(t, "lr=1e-4")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(fn=cmd_train)

    e = sub.add_parser(
        "evaluate", formatter_class=formatter, help="paper-protocol metrics on Booster, Middlebury, ETH3D, KITTI, SceneFlow, clearstereo"
    )
    e.add_argument("--checkpoint", required=True, help="official .pth or clearstereo checkpoint")
    e.add_argument(
        "--dataset", nargs="+", required=True, metavar="KIND=PATH", help="booster=Booster/train/balanced middlebury=MiddEval3/trainingH ..."
    )
    e.add_argument("--resolution", choices=["full", "half", "quarter"], help="default: quarter for booster, else full")
    e.add_argument("--limit", type=int, help="only the first N images of each dataset (default: all)")
    e.add_argument(
        "--save-predictions",
        help="folder for positive-disparity PFM files, DIR/KIND/ plus each image's name and folders (Bathroom/im0.pfm), as predict writes them (default: none written)",
    )
    e.add_argument("--out", help="results JSON (every number and the per-image values; default: none written)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    add_run_options(e)
    e.set_defaults(fn=cmd_evaluate)

    c = sub.add_parser("compare", formatter_class=formatter, help="several evaluation results side by side, with bar charts")
    c.add_argument("results", nargs="+", help="results JSON files written by evaluate --out")
    c.add_argument("--names", nargs="+", help="a name per run (default: the file names)")
    c.add_argument("--metric", nargs="+", default=["epe", "bad2"], help="metrics to compare (epe, rmse, bad1, bad2, bad3, ...)")
    c.add_argument(
        "--regions",
        nargs="+",
        metavar="PATTERN",
        help="only these regions (names or patterns: 'first/All' 'first/class*' 'behind/*'; default: every region with pixels)",
    )
    c.add_argument("--out", help="folder for one bar chart per dataset and metric (compare_DATASET_METRIC.png; default: none written)")
    c.set_defaults(fn=cmd_compare)
