"""Replay's call source over the store: the provider calls recorded in a run's artifacts."""

from __future__ import annotations

from collections.abc import Sequence

from common.schema.artifact import ProviderCall
from common.store_client import StoreClient


class StoreCallSource:
    """Implements :class:`common.providers.replay.CallSource` with the store client.

    The calls come from the artifact headers of the run (their provenance), in commit order;
    an unknown run is the store's NotFoundError.
    """

    def __init__(self, store: StoreClient) -> None:
        self.store = store

    def provider_calls(self, run_id: str) -> Sequence[ProviderCall]:
        headers = sorted(
            self.store.run(run_id).artifacts, key=lambda h: (h.created_at, h.stage, h.version)
        )
        return [call for header in headers for call in header.provenance.calls]
