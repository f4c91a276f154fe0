"""Providers of structured answers: one interface, one module per implementation.

* :mod:`.base` — :class:`CompletionRequest` in, :class:`Completion` out, the ``Provider`` ABC
* :mod:`.retry` — backoff on transient failures, re-asks on invalid answers, call recording
* :mod:`.anthropic_provider`, :mod:`.openai_provider`, :mod:`.gemini_provider` — the official
  SDKs
* :mod:`.heuristic` — a role's own rules; :mod:`.replay` — an earlier run's answers
* :mod:`.registry` — ``make_provider`` from a role's settings; :mod:`.config` — role lookup
* :mod:`.images` — PNG encoding and the sha256 references artifacts keep instead of images
"""
