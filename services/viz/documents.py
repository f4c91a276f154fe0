"""Markdown text documents of a run: one per artifact version, the run overview, failures.

The body of each document is :meth:`~common.contracts.artifact.Artifact.summary` with
``detail=True``; the head says where the version came from (inputs, the feedback that made it,
the provider).
"""

from __future__ import annotations

from common.contracts.artifact import Artifact, ArtifactHeader, ErrorRecord, Feedback
from common.contracts.messages import RunDetail
from common.lib.timing import run_times, timing_table


def feedback_text(feedback: Feedback) -> str:
    """``feedback fb-3 (text): "lift higher"`` — what a person asked for."""
    if feedback.text:
        what = f'(text): "{feedback.text}"'
    elif feedback.edit:
        what = "(edit): " + ", ".join(f"{k}={v}" for k, v in sorted(feedback.edit.items()))
    else:
        what = "(retry)"
    return f"feedback {feedback.id} to {feedback.stage} {what}"


def origin_line(header: ArtifactHeader, feedback: dict[str, Feedback]) -> str:
    """Which feedback made a version (or that it came from its inputs alone)."""
    if header.feedback_id is None:
        return "made from its inputs (no feedback)"
    known = feedback.get(header.feedback_id)
    if known is None:
        return f"made by feedback {header.feedback_id}"
    return "made by " + feedback_text(known)


def _provenance(header: ArtifactHeader) -> str:
    p = header.provenance
    parts = [f"producer `{p.producer}`"]
    if p.provider:
        parts.append(f"provider {p.provider}" + (f" / {p.model}" if p.model else ""))
    if p.latency_s:
        parts.append(f"{p.latency_s:.2f} s")
    if p.tokens_in or p.tokens_out:
        parts.append(f"{p.tokens_in} → {p.tokens_out} tokens")
    if p.calls:
        parts.append(f"{len(p.calls)} provider call(s)")
    return " · ".join(parts)


def stage_document(artifact: Artifact, detail: RunDetail) -> str:
    """Markdown of one artifact version: lineage, origin, provenance, then its content."""
    feedback = {f.id: f for f in detail.feedback if f.id}
    inputs = ", ".join(f"{s} v{v}" for s, v in sorted(artifact.inputs.items())) or "none"
    lines = [
        f"# {artifact.stage} v{artifact.version}",
        "",
        f"- run `{artifact.run_id}`, created {artifact.created_at.isoformat(timespec='seconds')}",
        f"- inputs: {inputs}",
        f"- {origin_line(artifact, feedback)}",
        f"- {_provenance(artifact)}",
        "",
        "```text",
        artifact.summary(detail=True),
        "```",
    ]
    return "\n".join(lines)


def errors_document(stage: str, errors: list[ErrorRecord]) -> str:
    """Markdown listing the failures of one stage, oldest first."""
    lines = [f"# {stage}: {len(errors)} failure(s)", ""]
    for error in errors:
        when = error.created_at.isoformat(timespec="seconds")
        retry = "retryable" if error.retryable else "not retryable"
        lines.append(f"- {when} ({retry}): {error.summary()}")
    return "\n".join(lines)


def run_document(detail: RunDetail) -> str:
    """Markdown overview: request, status, every stage's versions, where the time went
    (:mod:`common.lib.timing`), feedback and failures."""
    run = detail.run
    request = run.request
    verdict = run.status.upper() + (
        "" if run.success is None else (" — SUCCESS" if run.success else " — FAILURE")
    )
    lines = [
        f"# run {run.run_id}",
        "",
        f"**{request.instruction}** — robot {request.robot_id}, scene {request.scene}, "
        f"seed {request.seed}" + (f", skill {request.skill}" if request.skill else ""),
        "",
        f"status: {verdict}",
        "",
        "| stage | versions |",
        "|---|---|",
    ]
    versions: dict[str, list[int]] = {}
    for header in detail.artifacts:
        versions.setdefault(header.stage, []).append(header.version)
    lines += [f"| {stage} | {', '.join(f'v{v}' for v in vs)} |" for stage, vs in versions.items()]
    lines += ["", "## timing (ms)", "", *timing_table(run_times(detail.artifacts))]
    if detail.feedback:
        lines += ["", "## feedback", ""]
        made = {h.feedback_id: f"{h.stage} v{h.version}" for h in detail.artifacts if h.feedback_id}
        made |= {f.id: "re-asked inside its answer" for f in detail.feedback if f.inline}
        lines += [f"- {feedback_text(f)} → {made.get(f.id, 'pending')}" for f in detail.feedback]
    if detail.errors:
        lines += ["", "## failures", ""]
        lines += [f"- {e.summary()}" for e in detail.errors]
    return "\n".join(lines)


def evaluation_document(artifact: Artifact) -> str:
    """Markdown of the latest verdict with its measured metrics."""
    evaluation = artifact.content
    lines = [
        f"# {artifact.summary()}",
        "",
        f"of execution v{artifact.inputs.get('execution', '?')}",
    ]
    metrics = getattr(evaluation, "metrics", {})
    if metrics:
        lines += ["", "| metric | value |", "|---|---|"]
        lines += [f"| {k} | {v:.4g} |" for k, v in sorted(metrics.items())]
    return "\n".join(lines)
