"""Errors for bad user input. The CLI turns each into one clear message and exit code 2."""


class InputError(Exception):
    """A user-supplied file or value is wrong. str() names the file, line/key and column."""

    exit_code = 2
