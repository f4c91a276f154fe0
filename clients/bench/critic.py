"""Feedback rules for the refinement study (``gta2 bench --refine N``).

After a failed run, the critic sends one piece of targeted feedback to the stage that the
attribution blames, using the feedback phrases the heuristic agents document
(``services/agents/heuristic/README.md``); the run then recomputes downstream of that stage
and re-executes in the same scene. It returns None when it has no rule (refinement stops).

A stage that failed outright is retried. An execution failure is read from the step that
stopped the run — its action (the first word of the step's name) and how it stopped:

=====================================  ==========================================
the step that stopped                  feedback to the Parameter Setter
=====================================  ==========================================
lower / release / place, timed out     "release higher" (blocked above its target)
move / carry / lift, timed out         "more clearance" (caught on the way)
anything, stopped by force or clamp    "slower"
anything else                          "slower"
=====================================  ==========================================

A clean execution that misses the goal gets "slower" (pushed or poured too fast is the
commonest cause in the suite). The phrase follows the kind of failure (the attribution's
``outcome``), not whom the evidence blames: a rule-based stage or the geometric grounder,
retried on the same inputs, would give the same output again.
"""

from __future__ import annotations

import re

from clients.bench.attribution import BLAMED_ROLES, Attribution
from common.contracts.artifact import Feedback
from common.contracts.messages import RunDetail
from common.contracts.stages import ROLE_STAGES
from common.runtime.client import Gta2Client

TIMEOUT_PHRASES = {
    ("lower", "release", "place"): "release higher",
    ("move", "carry", "lift"): "more clearance",
}
DEFAULT_PHRASE = "slower"
_STOPPED_STEP = re.compile(r"step \d+ (?P<name>\w+) (?P<how>timed out|aborted)")


def execution_phrase(reason: str) -> str:
    """The feedback phrase for an execution that stopped with ``reason``."""
    match = _STOPPED_STEP.search(reason)
    if match is None or match["how"] != "timed out":
        return DEFAULT_PHRASE
    action = match["name"].split("_")[0]
    for actions, phrase in TIMEOUT_PHRASES.items():
        if action in actions:
            return phrase
    return DEFAULT_PHRASE


def rule_critic(
    task: str, attribution: Attribution, detail: RunDetail, client: Gta2Client
) -> Feedback | None:
    """Feedback for the blamed stage: a documented phrase, or a retry of that stage."""
    run_id = detail.run.run_id
    if attribution.outcome == "error" and attribution.stage in BLAMED_ROLES:
        return Feedback(run_id=run_id, stage=ROLE_STAGES[attribution.stage], retry=True)
    if attribution.outcome == "execution" or attribution.stage == "execution":
        return Feedback(
            run_id=run_id, stage="parameters", text=execution_phrase(attribution.reason)
        )
    if attribution.outcome == "goal_not_reached":
        return Feedback(run_id=run_id, stage="parameters", text=DEFAULT_PHRASE)
    return None
