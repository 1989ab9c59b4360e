"""User-facing errors: one line, naming the file and the reason, never a traceback."""


class AffordlearnError(Exception):
    """A problem the user must fix (bad input, missing artifact, bad config).

    The CLI prints ``str(error)`` on one line and exits non-zero; no traceback is shown.
    """


class ItemError(AffordlearnError):
    """A problem with one item (a capture, an affordance) that ``on_error=skip`` may skip."""

    def __init__(self, item: str, reason: str):
        super().__init__(f"{item}: {reason}")
        self.item = item
        self.reason = reason
