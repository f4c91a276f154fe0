"""What a stage's logic returns: its content and who produced it (no bus in here, so the
logic of a service can return it without importing the runtime's Zenoh parts)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from common.contracts.artifact import ProviderCall


@dataclass
class StageOutput:
    """What a ``process`` function returns: the content and who/what produced it."""

    content: Any
    provider: str = ""
    model: str = ""
    calls: list[ProviderCall] = field(default_factory=list)

    def tokens(self) -> tuple[int, int]:
        """Total (input, output) tokens over the calls."""
        return (sum(c.tokens_in for c in self.calls), sum(c.tokens_out for c in self.calls))
