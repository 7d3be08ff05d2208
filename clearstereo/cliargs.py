"""Arguments more than one subcommand takes (the subcommands import these; none imports the dispatcher)."""

from __future__ import annotations

import argparse


def add_set_option(parser: argparse.ArgumentParser, example: str) -> None:
    """The `--set KEY=VALUE` override every config-driven subcommand takes (repeatable)."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override any config field, e.g. --set {example} (repeat the flag for more; default: none)",
    )
