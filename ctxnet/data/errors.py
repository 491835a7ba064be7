"""Errors raised for bad input data."""


class DataError(ValueError):
    """Bad or missing input data; the message names the file, field or selection at fault."""
