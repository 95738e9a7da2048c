"""Frame logs through python-can: the format follows the file's suffix
(.blf Vector binary, .asc Vector ASCII, .log candump -L, .csv, ...)."""
from __future__ import annotations

import pathlib
import threading

import can


class LogError(Exception):
    pass


class LogSink:
    """A callable that logs each frame given to it; safe from several threads."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        try:
            self._writer = can.Logger(str(self.path))
        except ValueError as exc:  # unknown suffix
            raise LogError(f"cannot log to {self.path}: {exc}") from None
        except OSError as exc:
            raise LogError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        self._lock = threading.Lock()
        self.count = 0
        # Vector formats number their channels; a virtual bus names them.
        self._numbered = self.path.suffix.lower() in (".asc", ".blf")

    def __call__(self, msg: can.Message) -> None:
        if self._numbered and not isinstance(msg.channel, int):
            msg.channel = None
        with self._lock:
            self._writer.on_message_received(msg)
            self.count += 1

    def close(self) -> None:
        with self._lock:
            self._writer.stop()


def read(path):
    """The frames of a log file, in order."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise LogError(f"log file not found: {path}")
    try:
        return list(can.LogReader(str(path)))
    except ValueError as exc:
        raise LogError(f"cannot read {path}: {exc}") from None
    except Exception as exc:  # the readers raise assorted errors on bad content
        raise LogError(f"cannot parse {path} as a {path.suffix} log: {exc}") from None
