"""One random generator per run, split into independent named streams.

The same seed gives the same streams whatever else the run uses: each stream is derived from
(seed, stream key) alone, so adding a stream or a group does not shift the others.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, name: str) -> np.random.Generator:
    """The generator of stream ``name`` (e.g. "placement", "drift", "sensors", "controller/0")."""
    key = zlib.crc32(name.encode())
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(key,)))
