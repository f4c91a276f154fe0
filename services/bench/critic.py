"""Feedback rules for the refinement study (``gta2 bench --refine N``).

After a failed run, the critic sends one piece of targeted feedback to the stage that the
attribution blames, using the feedback phrases the heuristic agents document
(``services/agents/heuristic/README.md``); the run then recomputes downstream of that stage
and re-executes in the same scene. It returns None when it has no rule (refinement stops).
"""

from __future__ import annotations

from common.client import Gta2Client
from common.schema.artifact import Feedback
from common.schema.messages import RunDetail
from services.bench.attribution import Attribution

# What to say to whom, by attributed failure. Kept to the documented phrases so that the
# heuristic agents understand them; an LLM provider understands them as plain language.
RULES: dict[str, tuple[str, str | None]] = {
    "task_decomposer": ("decomposition", None),
    "skill_generator": ("lifted_skill", None),
    "parameter_setter": ("parameters", None),
    "vision": ("grounding", None),
    "execution": ("parameters", "slower"),
    "goal_not_reached": ("parameters", "lower"),
}


def rule_critic(
    task: str, attribution: Attribution, detail: RunDetail, client: Gta2Client
) -> Feedback | None:
    """Feedback for the blamed stage: a documented phrase, or a retry of that stage."""
    if attribution.stage not in RULES:
        return None
    stage, text = RULES[attribution.stage]
    if text is None:
        return Feedback(run_id=detail.run.run_id, stage=stage, retry=True)
    return Feedback(run_id=detail.run.run_id, stage=stage, text=text)
