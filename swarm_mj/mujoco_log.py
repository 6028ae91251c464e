"""MuJoCo's messages: to Python's logging instead of a MUJOCO_LOG.TXT in the working directory.

MuJoCo reports warnings (e.g. "Nan, Inf or huge value in QACC ... The simulation is unstable")
through a process-wide callback; ``install`` points it at the logger ``swarm_mj.mujoco``, and
``collect`` gathers what a run says, for its outputs (``summary.json``, a sweep's run record).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager

import mujoco

LOGGER = logging.getLogger("swarm_mj.mujoco")


def _forward(message: str) -> None:
    LOGGER.warning("MuJoCo: %s", message)


def install() -> None:
    """Route MuJoCo's warnings to ``LOGGER`` (idempotent)."""
    if mujoco.get_mju_user_warning() is not _forward:
        mujoco.set_mju_user_warning(_forward)


class _Collector(logging.Handler):
    def __init__(self, messages: list[str]):
        super().__init__(logging.WARNING)
        self.messages = messages

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@contextmanager
def collect() -> Iterator[list[str]]:
    """The MuJoCo messages logged while the block runs, in order."""
    install()
    messages: list[str] = []
    handler = _Collector(messages)
    LOGGER.addHandler(handler)
    try:
        yield messages
    finally:
        LOGGER.removeHandler(handler)
