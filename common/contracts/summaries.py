"""One-paragraph text summaries of artifacts, for the CLI and the viewer's text documents."""

from __future__ import annotations

from common.contracts.artifact import Artifact, ErrorRecord, TaskRequest
from common.contracts.grounding import Grounding
from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation, Execution
from common.contracts.program import Program
from common.contracts.skill import Decomposition, LiftedSkill, ParameterAssignment


def _vec(v: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{c:.3f}" for c in v) + ")"


def summarize_content(content: object, *, detail: bool = False) -> str:  # noqa: PLR0911
    """A short text for any stage content; ``detail`` adds every line (skills, programs)."""
    if isinstance(content, TaskRequest):
        return (
            f"{content.instruction!r} on robot {content.robot_id}, scene {content.scene} "
            f"seed {content.seed}" + (f", skill {content.skill}" if content.skill else "")
        )
    if isinstance(content, Observation):
        labels = ", ".join(sorted(set(content.labels.values())))
        h, w = content.depth_m.shape
        return f"{w}×{h} RGB-D, segments: {labels}"
    if isinstance(content, Decomposition):
        return (
            " → ".join(s.name for s in content.subtasks)
            if not detail
            else "\n".join(
                f"{i}. {s.name}: {s.description}" for i, s in enumerate(content.subtasks, 1)
            )
        )
    if isinstance(content, LiftedSkill):
        head = (
            f"{len(content.steps)} steps, "
            f"{sum(len(s.controllers) for s in content.steps)} controllers, "
            f"placeholders: {', '.join('$' + p.name for p in content.parameters) or 'none'}"
        )
        if not detail:
            return head
        lines = [head]
        for i, step in enumerate(content.steps, 1):
            lines.append(f"{i}. {step.subtask}")
            lines.extend(f"   [{j}] {c.render()}" for j, c in enumerate(step.controllers, 1))
        return "\n".join(lines)
    if isinstance(content, ParameterAssignment):
        return ", ".join(f"{k}={v.value} {v.unit}" for k, v in sorted(content.values.items()))
    if isinstance(content, Grounding):
        lines = [
            f"{k} → {_vec(v.position)} [{v.evidence.method}]"
            for k, v in sorted(content.keypoints.items())
        ]
        lines += [
            f"{k} → {_vec(v.vector)} [{v.evidence.method}]" for k, v in sorted(content.axes.items())
        ]
        return (
            "\n".join(lines)
            if detail
            else f"{len(content.keypoints)} keypoints, {len(content.axes)} axes"
        )
    if isinstance(content, Program):
        return (
            content.rendering
            if detail
            else (f"{len(content.steps)} steps, {len(content.features)} features")
        )
    if isinstance(content, Execution):
        steps = ", ".join(f"{s.name}:{s.status}" for s in content.steps)
        return (
            f"{content.status} in {content.sim_time_s:.1f} s robot time "
            f"({content.wall_time_s:.1f} s wall); {steps}"
            + (f"; {content.reason}" if content.reason else "")
        )
    if isinstance(content, Evaluation):
        verdict = "SUCCESS" if content.success else "FAILURE"
        return f"{verdict}: {content.predicate}" + (
            f" — {content.message}" if content.message else ""
        )
    return type(content).__name__


def summarize(artifact: Artifact, *, detail: bool = False) -> str:
    """``stage vN: summary``."""
    return f"{artifact.stage} v{artifact.version}: " + summarize_content(
        artifact.content, detail=detail
    )


def summarize_error(error: ErrorRecord) -> str:
    """``stage FAILED [code]: reason (hint)``."""
    hint = f" (hint: {error.hint})" if error.hint else ""
    return f"{error.stage} FAILED [{error.code}]: {error.reason}{hint}"
