"""Mutated payloads of a schema: what a buggy or hostile third-party client could send.

Each payload starts from a valid sample of the schema (:func:`tests.support.samples.all_samples`)
and is broken one way: bytes flipped or cut off, a field removed, retyped or set out of any
sensible range (deep inside nested messages too), the claimed schema or its version wrong, or
no gta2 encoding at all. Seeded, so a failure names the payload that caused it.
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from common.contracts import codec
from common.contracts.base import Model

ODD_VALUES: tuple[Any, ...] = (
    None,
    -5,
    0,
    2**64 - 1,
    -(2**63),
    math.nan,
    math.inf,
    -1e300,
    "",
    "x" * 10_000,
    "../../etc/passwd",
    "**",
    "a/b",
    True,
    [],
    [1, "two", None],
    {},
    {"unexpected": 1},
    b"\x00\xff",
)
"""Replacements for a field's value: wrong types, wrong signs, absurd sizes, key wildcards."""


@dataclass(frozen=True)
class Payload:
    """One query payload and the encoding it claims; ``how`` says what was mutated."""

    data: bytes
    encoding: str
    how: str


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every path to a field or list item inside an unpacked message."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield (*prefix, key)
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list) and len(value) <= 16:
        for index, item in enumerate(value):
            yield (*prefix, index)
            yield from _paths(item, (*prefix, index))


def _parent(tree: Any, path: tuple[Any, ...]) -> Any:
    for step in path[:-1]:
        tree = tree[step]
    return tree


def mutations(sample: Model, count: int, rng: random.Random, schemas: list[str]) -> list[Payload]:
    """``count`` mutated payloads of ``sample``'s schema."""
    data, encoding = codec.encode(sample)
    tree = codec.unpack(data)
    paths = list(_paths(tree))
    out: list[Payload] = []
    for _ in range(count):
        kind = rng.choice(("flip", "cut", "field", "field", "field", "drop", "schema", "enc"))
        if kind == "flip":
            mutated = bytearray(data)
            for _ in range(rng.randint(1, 4)):
                mutated[rng.randrange(len(mutated))] = rng.randrange(256)
            out.append(Payload(bytes(mutated), encoding, "bytes flipped"))
        elif kind == "cut":
            out.append(Payload(data[: rng.randrange(len(data))], encoding, "cut short"))
        elif kind in ("field", "drop") and paths:
            copy = codec.unpack(data)
            path = rng.choice(paths)
            parent = _parent(copy, path)
            if kind == "drop" and isinstance(parent, dict):
                del parent[path[-1]]
                how = f"{'.'.join(map(str, path))} removed"
            else:
                value = rng.choice(ODD_VALUES)
                parent[path[-1]] = value
                how = f"{'.'.join(map(str, path))} = {str(value)[:40]!r}"
            out.append(Payload(codec.pack_value(copy), encoding, how))
        elif kind == "schema":
            other = rng.choice(schemas)
            version = rng.choice((1, 1, 0, 99))
            claimed = f"application/msgpack;gta2.{other}/{version}"
            out.append(Payload(data, claimed, f"claims {other}/{version}"))
        else:
            claimed = rng.choice(("", "text/plain", "application/json", "application/msgpack"))
            out.append(Payload(data, claimed, f"encoding {claimed!r}"))
    return out
