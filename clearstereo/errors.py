"""The one base class of user errors: the command line reports these in one line with exit status 2.

Each package derives its own (SchemaError, DatasetError, CheckpointError, ...) so that a caller can catch
exactly what it expects; bugs keep their traceback because they are not UserErrors.
"""

EXIT_USER_ERROR = 2


class UserError(Exception):
    """Bad input from the user: reported in one line, no traceback."""
