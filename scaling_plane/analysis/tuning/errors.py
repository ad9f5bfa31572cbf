"""The tuner's one kind of error."""


class TuneError(ValueError):
    """A tuning run that cannot start, with a one-line message for people."""
