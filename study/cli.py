"""`clearstereo study STUDY.yaml --out DIR`."""

from __future__ import annotations

import logging

log = logging.getLogger("clearstereo")


def cmd_study(args) -> int:
    from clearstereo.model.runtime import require_torch

    require_torch()
    from clearstereo.dataset.sharding import parse_shard
    from clearstereo.errors import UserError
    from clearstereo.study.run import run_study

    if args.wait_timeout is not None and args.wait_timeout <= 0:
        raise UserError(f"--wait-timeout {args.wait_timeout:g}: expected seconds > 0")
    s = run_study(
        args.study,
        args.out,
        shard=parse_shard(args.shard),
        progress=not args.quiet,
        wait_timeout=args.wait_timeout,
        allow_unequal=args.allow_unequal,
    )
    if s["report"]:
        log.info("done in %.1f min: %s", s["seconds"] / 60, ", ".join(s["report"]["files"][:2]))
    return 0


def add_parsers(sub, formatter) -> None:
    p = sub.add_parser(
        "study",
        formatter_class=formatter,
        help="a fine-tuning experiment: arms x seeds trained, evaluated on held-out sets, compared with a control",
    )
    p.add_argument("study", help="study file (configs/study_*.yaml)")
    p.add_argument("--out", required=True, help="study folder (data, runs, evaluations, study.md, study.json, plots/); rerun to resume")
    p.add_argument("--shard", help="I/N: every N-th sample of each data set and every N-th run (default: SLURM array, else all)")
    p.add_argument(
        "--wait-timeout",
        type=float,
        metavar="SECONDS",
        help="a shard waiting for another shard's data or run gives up after this long, exit 2 (default: waits for ever)",
    )
    p.add_argument(
        "--allow-unequal",
        action="store_true",
        help="compare arms whose distinct pairs or steps differ from the control's (warned, and said in study.md) instead of refusing",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(fn=cmd_study)
