"""Reading a model's answer: JSON out of text, validation, and the error text fed back.

Shared by every provider, so that an answer is judged the same way whoever produced it (a
model, a role's rules, or a replay).
"""

from __future__ import annotations

import json
import re
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from common.contracts.errors import SchemaError

T = TypeVar("T", bound=BaseModel)

_FENCE = re.compile(r"^```[a-zA-Z0-9_-]*\s*\n?(.*?)\n?```$", re.DOTALL)
_MAX_SHOWN_ERRORS = 8
_MAX_SHOWN_INPUT = 80


def parse_json_text(text: str) -> Any:
    """Parse a model's JSON answer, forgiving code fences and prose around one object.

    Raises ValueError with a message a model can act on.
    """
    stripped = text.strip()
    fenced = _FENCE.match(stripped)
    if fenced:
        stripped = fenced.group(1).strip()
    try:
        return json.loads(stripped)
    except json.JSONDecodeError as exc:
        start, end = stripped.find("{"), stripped.rfind("}")
        if 0 < start < end:
            try:
                return json.loads(stripped[start : end + 1])
            except json.JSONDecodeError:
                pass
        excerpt = stripped[:200] if stripped else "(empty)"
        raise ValueError(
            f"malformed JSON: {exc.msg} at line {exc.lineno} column {exc.colno}; "
            f"the answer began {excerpt!r}"
        ) from exc


def describe_validation_error(exc: ValidationError) -> str:
    """A compact, model-readable list of what failed validation and where."""
    errors = exc.errors(include_url=False)
    lines = []
    for error in errors[:_MAX_SHOWN_ERRORS]:
        location = ".".join(str(part) for part in error["loc"]) or "(top level)"
        line = f"{location}: {error['msg']}"
        if error["type"] != "missing":
            shown = repr(error.get("input"))
            if len(shown) > _MAX_SHOWN_INPUT:
                shown = shown[: _MAX_SHOWN_INPUT - 3] + "..."
            line += f" (got {shown})"
        lines.append(line)
    if len(errors) > _MAX_SHOWN_ERRORS:
        lines.append(f"... and {len(errors) - _MAX_SHOWN_ERRORS} more")
    return "; ".join(lines)


def validate_candidate(candidate: Any, schema: type[T]) -> tuple[T | None, str | None]:
    """(object, None) when ``candidate`` validates against ``schema``, else (None, problem)."""
    try:
        return schema.model_validate(candidate), None
    except ValidationError as exc:
        return None, f"schema violation: {describe_validation_error(exc)}"
    except SchemaError as exc:
        return None, f"schema violation: {exc.message}"


def reask_text(problem: str, schema_name: str) -> str:
    """What the model reads after an unusable answer."""
    return (
        f"Your previous answer could not be used: {problem}\n"
        f"Answer again with one complete {schema_name} object that satisfies the schema. "
        "Correct what the error names and keep everything else as it was."
    )
