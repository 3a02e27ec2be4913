"""Quiet output for the ``d2f`` command: third-party log lines kept off the terminal unless ``--debug``.

mediapipe's hand landmarker (the hand backend of ``d2f.flow``) loads TensorFlow Lite, whose C++ code logs
through absl and glog straight to file descriptor 2 ("INFO: Created TensorFlow Lite XNNPACK delegate
for CPU.", "W0000 00:00:… inference_feedback_manager.cc:114] …"). No environment variable silences
all of them once the library is loaded, so the command routes descriptor 2 through a pipe and drops
the lines that match :data:`NOISE`; every other byte reaches the terminal unchanged (d2f's own stage
lines, errors, progress bars). ``--debug`` leaves descriptor 2 alone and shows everything.

Only the ``d2f`` program uses this (``d2f.cli.main`` called with no arguments, as the console script
calls it); importing d2f or calling ``main([...])`` in a test changes nothing.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import threading

# One line of third-party logging: TensorFlow Lite's own INFO lines, absl's "before InitializeLog" notice,
# glog/absl C++ lines ("W0000 00:00:1798187594.073238   19564 file.cc:114] ..."), absl-py's Python lines.
NOISE = re.compile(
    rb"^(?:INFO: (?:Created|Initialized) TensorFlow Lite"
    rb"|WARNING: All log messages before absl::InitializeLog\(\) is called"
    rb"|[IWEF]\d{4} [\d:.]+\s+\d+ [\w./+-]+:\d+\] "
    rb"|(?:INFO|WARNING|ERROR):absl:)"
)
_SEPARATOR = re.compile(rb"(\r\n|\r|\n)")
_LEADS = b"IWEF"  # a partial line that may still become a NOISE line starts with one of these


def is_noise(line: bytes) -> bool:
    """True for one line (without its newline) of third-party logging."""
    return NOISE.match(line) is not None


class _Filter:
    """Reads the pipe that descriptor 2 now writes into; forwards all but the NOISE lines to ``out_fd``."""

    def __init__(self, read_fd: int, out_fd: int):
        self.read_fd, self.out_fd = read_fd, out_fd
        self.pending = b""      # the start of a line not yet forwarded (it may still turn out to be noise)
        self.mid_line = False   # part of the current line was forwarded already: forward the rest as it comes
        self.thread = threading.Thread(target=self._run, name="d2f-quiet-stderr", daemon=True)

    def _write(self, data: bytes) -> None:
        while data:
            try:
                n = os.write(self.out_fd, data)
            except OSError:  # the terminal went away: nothing more to show
                return
            data = data[n:]

    def feed(self, chunk: bytes) -> None:
        data = self.pending + chunk
        self.pending = b""
        # a carriage return ends a line too: a progress bar redraws itself after one, and a worker
        # process's log line can follow it on the same terminal line (d2f eval's TensorFlow Lite line)
        parts = _SEPARATOR.split(data)
        rest = parts.pop()
        out = []
        for line, sep in zip(parts[0::2], parts[1::2]):
            if self.mid_line or not is_noise(line):
                out.append(line + sep)
            self.mid_line = False
        if rest:
            if self.mid_line or rest[:1] not in _LEADS or len(rest) > 512:
                out.append(rest)  # a progress bar or a prompt: show it now
                self.mid_line = True
            else:
                self.pending = rest
        if out:
            self._write(b"".join(out))

    def close(self) -> None:
        if self.pending and (self.mid_line or not is_noise(self.pending)):
            self._write(self.pending)
        self.pending = b""

    def _run(self) -> None:
        while True:
            try:
                chunk = os.read(self.read_fd, 65536)
            except OSError:
                break
            if not chunk:
                break
            self.feed(chunk)
        self.close()


@contextlib.contextmanager
def quiet_stderr():
    """Within the block, descriptor 2 drops third-party log lines (:data:`NOISE`); restored on exit."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
        read_fd, write_fd = os.pipe()
    except (OSError, ValueError, AttributeError):  # no descriptor 2 to route (an embedded interpreter)
        yield
        return
    filt = _Filter(read_fd, saved)
    os.dup2(write_fd, 2)
    os.close(write_fd)
    filt.thread.start()
    try:
        yield
    finally:
        with contextlib.suppress(Exception):
            sys.stderr.flush()
        os.dup2(saved, 2)            # the pipe's last writer in this process closes: the filter sees EOF
        filt.thread.join(timeout=5)  # a child that still holds the pipe must not keep the command from ending
        with contextlib.suppress(OSError):
            os.close(read_fd)
        os.close(saved)
