"""The error of bad network input."""


class NetworkError(ValueError):
    """Invalid network input; the message names the file, the item and the field."""


def where(path) -> str:
    """'PATH: ' for a message about a file, '' for a network built in Python."""
    return f"{path}: " if path else ""


class NetworkWarning(UserWarning):
    """A value that is valid but far outside the physiological range (a likely unit slip)."""
