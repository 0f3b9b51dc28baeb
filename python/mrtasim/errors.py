"""The exceptions of mrtasim: one per error code of the C++ library
(mrta/error.hpp), each carrying where in an input the error is."""

__all__ = ["Error", "BadInputError", "PluginFailureError", "IOFailureError",
           "CancelledError", "InternalError"]


class Error(Exception):
    """An error of mrtasim. ``str(error)`` is the whole message (it names the
    file, line, column and key where they are known); ``file``, ``line``,
    ``column`` and ``key`` give them apart, None when unknown."""

    code = "internal"

    def __init__(self, message, file=None, line=None, column=None, key=None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column
        self.key = key


class BadInputError(Error, ValueError):
    """A scenario, trace, sweep or argument mrtasim refuses; nothing ran."""

    code = "bad_input"


class PluginFailureError(Error):
    """A run could not finish: the allocator reported an error or crashed."""

    code = "plugin_failure"


class IOFailureError(Error, OSError):
    """A file could not be read or written (a full disk, permissions...)."""

    code = "io"


class CancelledError(Error):
    """The work was cancelled (e.g. by Ctrl-C) before it finished."""

    code = "cancelled"


class InternalError(Error):
    """Exhausted memory, or a bug of mrtasim."""

    code = "internal"
