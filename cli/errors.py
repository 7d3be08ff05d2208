"""User-facing errors of the command line (kept apart so `python -m cli.main` and the entry point agree)."""

EXIT_USER_ERROR = 2


class UserError(Exception):
    """Bad input from the user: reported in one line, no traceback."""
