"""The `clearstereo` console script: one thin dispatcher. Each package registers its own subcommands
(`render.cli`, `model.cli`, `training.cli`) and imports its heavy libraries only when one of them runs, so
`preview` never loads torch and `train` never loads a renderer."""

from __future__ import annotations

import argparse
import logging
import sys

from clearstereo.errors import EXIT_USER_ERROR, UserError


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each flag's default in --help (when it has one)."""


def add_set_option(parser: argparse.ArgumentParser, example: str) -> None:
    """The `--set KEY=VALUE` override every config-driven subcommand takes (repeatable)."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override any config field, e.g. --set {example} (repeat the flag for more)",
    )


def build_parser() -> argparse.ArgumentParser:
    from clearstereo import __version__
    from clearstereo.model import cli as model_cli
    from clearstereo.render import cli as render_cli
    from clearstereo.training import cli as training_cli

    p = argparse.ArgumentParser(
        prog="clearstereo",
        formatter_class=_HelpFormatter,
        description="Transparent/specular stereo datasets with exact ground truth, training and evaluation.",
    )
    p.add_argument("--version", action="version", version=f"clearstereo {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (render_cli, model_cli, training_cli):
        module.add_parsers(sub, _HelpFormatter)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO, format="%(asctime)s %(name)s: %(message)s", datefmt="%H:%M:%S"
    )
    try:
        return args.fn(args)
    except UserError as e:
        print(f"clearstereo: error: {e}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("clearstereo: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
