"""The `clearstereo` console script: one thin dispatcher. Each package registers its own subcommands
(`dataset.cli`, `model.cli`, `training.cli`, `study.cli`) and imports its heavy libraries only when one of them runs, so
`preview` never loads torch and `train` never loads a renderer."""

from __future__ import annotations

import argparse
import logging
import sys

from clearstereo.errors import EXIT_USER_ERROR, UserError


class _HelpFormatter(argparse.HelpFormatter):
    """Adds a flag's default to its --help line where it has a real one and the text does not already say it
    (a default of None means 'taken from the preset or config', which the help text says in words)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.required or action.default in (None, False, argparse.SUPPRESS) or action.default == []:
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """No abbreviated long flags (--num-scene is a typo, not --num-scenes); an unknown flag is named before a
    missing required one."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def parse_args(self, args=None, namespace=None):
        ns, extra = self.parse_known_args(args, namespace)
        if extra:
            reporter = _chosen_subcommand(self, sys.argv[1:] if args is None else list(args)) or self
            reporter.error(f"unrecognized arguments: {' '.join(extra)}")
        return ns

    def parse_known_args(self, args=None, namespace=None):
        try:
            return super().parse_known_args(args, namespace)
        except _MissingRequired as e:
            argv = sys.argv[1:] if args is None else list(args)
            unknown = _unknown_flags(self, argv)
            reporter = _chosen_subcommand(self, argv) or self  # its prog and its flags for the help and the hint
            reporter._reporting = True
            reporter.error(f"unrecognized arguments: {' '.join(unknown)}" if unknown else str(e))

    def error(self, message):
        if message.startswith("the following arguments are required") and not getattr(self, "_reporting", False):
            raise _MissingRequired(message)
        # one line, as every other user error (the usage is one --help away)
        if message.startswith("unrecognized arguments: "):
            import difflib

            flags = [f for f in self._option_string_actions if f.startswith("--")]
            close = [
                (word, difflib.get_close_matches(word.split("=", 1)[0], flags, 1))
                for word in message.removeprefix("unrecognized arguments: ").split()
                if word.startswith("--")
            ]
            words = message.removeprefix("unrecognized arguments: ").split()
            top = {"-v", "--verbose", "--version"} & set(words)
            if top and self.prog != "clearstereo":
                flag = sorted(top)[0]
                message += f"; {flag} goes before the subcommand: clearstereo {flag} {self.prog.removeprefix('clearstereo').strip()} ..."
            else:
                message += "".join(f"; did you mean {m[0]} for {w}?" for w, m in close if m)
        command = self.prog.removeprefix("clearstereo").strip()
        self.exit(EXIT_USER_ERROR, f"clearstereo: error: {command + ': ' if command else ''}{message} (see {self.prog} --help)\n")


class _MissingRequired(Exception):
    pass


def _chosen_subcommand(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.ArgumentParser | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return next((action.choices[w] for w in argv if w in action.choices), None)
    return None


def _unknown_flags(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """The --flags in argv that neither the parser nor the chosen subcommand knows."""
    known = set(parser._option_string_actions)
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for word in argv:
                if word in action.choices:
                    known |= set(action.choices[word]._option_string_actions)
    return [a.split("=", 1)[0] for a in argv if a.startswith("--") and a.split("=", 1)[0] not in known]


def build_parser() -> argparse.ArgumentParser:
    from clearstereo import __version__
    from clearstereo.dataset import cli as dataset_cli
    from clearstereo.model import cli as model_cli
    from clearstereo.study import cli as study_cli
    from clearstereo.training import cli as training_cli

    p = _Parser(
        prog="clearstereo",
        formatter_class=_HelpFormatter,
        description="Transparent/specular stereo datasets with exact ground truth, training and evaluation.",
    )
    p.add_argument("--version", action="version", version=f"clearstereo {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    for module in (dataset_cli, model_cli, training_cli, study_cli):
        module.add_parsers(sub, _HelpFormatter)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    import os

    rank = int(os.environ.get("RANK", "0") or 0)  # under torchrun only rank 0 logs progress; the others warn
    level = logging.DEBUG if args.verbose else logging.INFO
    logging.basicConfig(level=level if rank == 0 else logging.WARNING, format="%(asctime)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    for noisy in ("PIL", "matplotlib"):  # their debug lines (PNG chunks, font lookups) drown ours under -v
        logging.getLogger(noisy).setLevel(logging.WARNING)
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
