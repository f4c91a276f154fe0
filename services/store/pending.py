"""Which work is pending, and where a run stands — computed from the store's records.

A stage S of a run is *pending* when every input stage of S has a version and

* S has no version yet, or
* S's latest version is stale (one of the inputs it recorded has a newer version), or
* feedback addressed to S has not been consumed (no artifact or error of S carries its id;
  a re-ask the agent was sent inside its own completion, ``inline``, is only a record),

unless an error record of S already covers exactly these inputs and this feedback (a failed
stage waits for ``gta2 retry`` or new inputs instead of failing again and again), or an
input of S is itself out of date: computed from a version older than the latest, it is due
to be recomputed, and S waits for it instead of mixing versions (a new parameter assignment
with the grounding of the old skill).

A robot works its queue in submission order: the first version of a stage in
:data:`QUEUED_STAGES` (the execution) waits until every run submitted earlier to the same robot
has executed or stopped with an error (:meth:`~services.store.db.StoreDB.run_ahead`); the
store's pending reply names the run it waits for, so the worker is woken when that one is done.

Artifacts made while a program ran (re-observations, their groundings and programs: a
:class:`~common.contracts.artifact.RegroundMark`) are lineage, not work: they are never a
stage's latest version, so they make nothing pending.
"""

from __future__ import annotations

from dataclasses import dataclass

from common.contracts.artifact import ArtifactHeader, ErrorRecord, Feedback
from common.contracts.messages import RunStatus
from common.contracts.stages import STAGE_INPUTS, STAGES, Stage
from services.store.db import StoreDB

QUEUED_STAGES: tuple[Stage, ...] = ("execution",)
"""Stages a robot produces for its runs in the order they were submitted."""


@dataclass(frozen=True)
class RunRecords:
    """One run's headers, errors and feedback, as read in one go."""

    headers: list[ArtifactHeader]
    errors: list[ErrorRecord]
    feedback: list[Feedback]

    @classmethod
    def load(cls, db: StoreDB, run_id: str) -> RunRecords:
        return cls(db.headers(run_id), db.errors(run_id), db.feedback(run_id))

    def latest(self) -> dict[Stage, ArtifactHeader]:
        """Each stage's latest version; artifacts made while a program ran do not count."""
        out: dict[Stage, ArtifactHeader] = {}
        for header in self.headers:
            if header.reground is not None:
                continue
            if header.stage not in out or header.version > out[header.stage].version:
                out[header.stage] = header
        return out


def _unconsumed_feedback(records: RunRecords, stage: Stage) -> Feedback | None:
    used = {h.feedback_id for h in records.headers if h.stage == stage and h.feedback_id}
    used |= {e.feedback_id for e in records.errors if e.stage == stage and e.feedback_id}
    return next(
        (f for f in records.feedback if f.stage == stage and f.id not in used and not f.inline),
        None,
    )


@dataclass(frozen=True)
class Pending:
    """Work to do for one stage of one run: the input versions and the feedback to apply."""

    inputs: dict[Stage, int]
    feedback: Feedback | None


def pending_item(records: RunRecords, stage: Stage) -> Pending | None:
    """The pending work of ``stage`` for one run, or None if nothing is to be done."""
    latest = records.latest()
    needed = STAGE_INPUTS[stage]
    if not needed or any(s not in latest for s in needed):
        return None
    if any(_stale_chain(latest, s, missing_is_stale=False) for s in needed):
        return None  # an input is due to be recomputed: wait for it rather than mix versions
    current = {s: latest[s].version for s in needed}
    feedback = _unconsumed_feedback(records, stage)
    if stage in latest and feedback is None:
        recorded = latest[stage].inputs
        stale = any(s in latest and latest[s].version > v for s, v in recorded.items())
        if not stale:
            return None
    feedback_id = feedback.id if feedback else None
    for error in records.errors:
        if error.stage == stage and error.inputs == current and error.feedback_id == feedback_id:
            return None
    return Pending(inputs=current, feedback=feedback)


def run_status(records: RunRecords) -> RunStatus:
    """``completed`` once an up-to-date evaluation exists and nothing is pending, ``error``
    when a stage failed and nothing else can move, otherwise ``running``."""
    if any(pending_item(records, stage) is not None for stage in STAGES):
        return "running"
    latest = records.latest()
    if "evaluation" in latest and not _stale_chain(latest, "evaluation"):
        return "completed"
    return "error" if records.errors else "running"


def _stale_chain(
    latest: dict[Stage, ArtifactHeader], stage: Stage, *, missing_is_stale: bool = True
) -> bool:
    """Whether ``stage``'s latest version, or one it was computed from, recorded an input
    older than that input's latest version (it is due to be recomputed). An input the run
    does not hold counts as stale unless ``missing_is_stale`` is off (a stored skill's
    lifted skill, reused, records inputs of another run)."""
    for input_stage, version in latest[stage].inputs.items():
        if input_stage not in latest:
            if missing_is_stale:
                return True
            continue
        if latest[input_stage].version > version or _stale_chain(
            latest, input_stage, missing_is_stale=missing_is_stale
        ):
            return True
    return False
