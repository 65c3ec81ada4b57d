"""Errors that reach the user as a one-line message instead of a traceback."""


class UserError(Exception):
    """Bad input from the user: the message names the file, field or value and says how to fix it.

    The command line prints ``error: <message>`` and exits with status 2.
    """
