"""What the file schemas (scenario, task files) share: the model that holds a key, for messages
that list the keys allowed there and suggest the nearest."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel


def model_at(root: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The pydantic model (below ``root``) whose field ``loc[-1]`` is; None where there is none."""
    model: Any = root
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = getattr(model, "model_fields", {}).get(part)
        if field is None:
            return None
        candidates = [field.annotation, *getattr(field.annotation, "__args__", ())]
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
        if model is None:
            return None
    return model
