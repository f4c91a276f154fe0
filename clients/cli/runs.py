"""``gta2 submit | runs | show | prompt | feedback | edit | retry | skills | reuse``."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable

from common.contracts.artifact import Artifact, ErrorRecord, Feedback, TaskRequest
from common.contracts.errors import ConfigError
from common.contracts.messages import PromptQuery, RunDetail, SkillSave
from common.contracts.stages import AGENT_STAGES, stage_named
from common.lib.timing import run_times, timing_table
from common.runtime.client import Event, Gta2Client

Out = Callable[[str], None]

PROMPT_ROLES = tuple(spec.role for spec in AGENT_STAGES)
"""The roles ``gta2 prompt`` shows, in pipeline order."""


def parse_pairs(pairs: list[str], what: str) -> dict[str, str]:
    """``["a=1", "b=x y"]`` → ``{"a": "1", "b": "x y"}``; a pair without '=' is an error."""
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"{what} {pair!r} is not key=value")
        out[key.strip()] = value.strip()
    return out


def print_event(out: Out) -> Callable[[Event], None]:
    """Print each artifact or error as it is committed, with its latency."""

    def show(event: Event) -> None:
        if isinstance(event, ErrorRecord):
            out("  " + event.summary())
        elif isinstance(event, Artifact):
            latency = event.provenance.latency_s
            timing = f" [{latency:.2f} s]" if latency else ""
            out(f"  {event.summary()}{timing}")

    return show


def verdict(detail: RunDetail) -> str:
    """``SUCCESS``/``FAILURE``/``ERROR`` line for a finished run."""
    run = detail.run
    if run.status == "completed":
        return f"run {run.run_id}: {'SUCCESS' if run.success else 'FAILURE'}"
    return f"run {run.run_id}: {run.status.upper()}"


def follow(
    client: Gta2Client,
    run_id: str,
    args: argparse.Namespace,
    out: Out,
    since: RunDetail | None = None,
) -> int:
    """Wait for a run if ``--wait``; exit status 0 on success."""
    if not getattr(args, "wait", False):
        return 0
    detail = client.wait(run_id, timeout_s=args.timeout, on_event=print_event(out), since=since)
    out(verdict(detail))
    return 0 if detail.run.status == "completed" and detail.run.success else 1


def _submit_and_follow(
    client: Gta2Client, args: argparse.Namespace, out: Out, instruction: str, skill: str | None
) -> int:
    request = TaskRequest(
        instruction=instruction,
        scene=args.scene,
        seed=args.seed,
        condition=args.condition,
        robot_id=args.robot,
        skill=skill,
        perturbation=args.perturb,
        regrounding=args.regrounding,
        tags=parse_pairs(args.tag or [], "tag"),
    )
    run_id = client.submit(request)
    out(run_id)
    return follow(client, run_id, args, out)


def cmd_submit(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    return _submit_and_follow(client, args, out, args.instruction, None)


def cmd_reuse(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    skill = client.store.skill(args.skill)
    return _submit_and_follow(client, args, out, args.instruction or skill.instruction, skill.name)


def cmd_runs(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    for run in client.store.runs(limit=args.limit).runs:
        result = "" if run.success is None else ("success" if run.success else "failure")
        out(
            f"{run.run_id}  {run.status:<9} {result:<8} {run.request.scene:<22} "
            f"seed {run.request.seed:<4} {run.request.instruction!r}"
        )
    return 0


def cmd_show(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    detail = client.store.run(args.run)
    run = detail.run
    out(f"run {run.run_id} ({run.status}) created {run.created_at:%Y-%m-%d %H:%M:%S}")
    if args.timing:
        out("\n".join(timing_table(run_times(detail.artifacts))))
        return 0
    feedback = {f.id: f for f in detail.feedback}
    for header in detail.artifacts:
        artifact = client.store.read(run.run_id, header.stage, header.version)
        inputs = ", ".join(f"{s} v{v}" for s, v in header.inputs.items()) or "-"
        made_by = header.provenance.provider or header.provenance.producer
        why = ""
        if header.feedback_id and header.feedback_id in feedback:
            f = feedback[header.feedback_id]
            why = f"  ← feedback {f.id}: " + (f.text or (f"edit {f.edit}" if f.edit else "retry"))
        if header.reground is not None:
            mark = header.reground
            why = (
                f"  ⟲ re-grounding {mark.point} while program v{mark.program} ran, "
                f"before step {mark.step + 1}"
            )
        out(
            f"\n== {header.stage} v{header.version} (from {inputs}; by {made_by}; "
            f"{header.provenance.latency_s:.2f} s){why}"
        )
        out(artifact.summary(detail=args.detail).split(": ", 1)[1])
    for error in detail.errors:
        out("\n!! " + error.summary())
    for repair in (f for f in detail.feedback if f.origin == "repair"):
        how = "re-asked inside its answer" if repair.inline else "sent back to its agent"
        out(f"\n<< {repair.stage} repair {repair.id}, {how}: {repair.text}")
    return 0


def _send_feedback(client: Gta2Client, args: argparse.Namespace, out: Out, **fields) -> int:
    stage = stage_named(args.stage)
    before = client.store.run(args.run)
    stored = client.feedback(Feedback(run_id=args.run, stage=stage, **fields))
    out(f"feedback {stored.id} → {stage} of {args.run}")
    return follow(client, args.run, args, out, since=before)


def cmd_feedback(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    return _send_feedback(client, args, out, text=" ".join(args.text))


def cmd_edit(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    return _send_feedback(client, args, out, edit=parse_pairs(args.pairs, "edit"))


def cmd_retry(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    return _send_feedback(client, args, out, retry=True)


def cmd_skills(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    if args.action == "save":
        if not args.run or not args.name:
            raise ConfigError("usage: gta2 skills save RUN NAME")
        skill = client.store.save_skill(
            SkillSave(
                run_id=args.run,
                name=args.name,
                description=args.description or "",
                overwrite=args.overwrite,
            )
        )
        out(f"saved skill {skill.name} from run {skill.source_run}")
        return 0
    for skill in client.store.skills():
        steps = len(skill.lifted_skill.steps)
        out(f"{skill.name:<24} {steps} steps  from {skill.source_run}  {skill.instruction!r}")
    return 0


def cmd_prompt(client: Gta2Client, args: argparse.Namespace, out: Out) -> int:
    """Print what ``args.role``'s provider is sent for ``args.run`` (asked of the agents
    service hosting the role, which builds it exactly as for a completion)."""
    query = PromptQuery(run_id=args.run, role=args.role, version=args.version)
    reply = client.prompt(query)
    inputs = ", ".join(f"{stage} v{version}" for stage, version in reply.inputs.items())
    model = f" ({reply.model})" if reply.model else ""
    out(f"{reply.role} via {reply.provider}{model}, from {inputs}")
    out("\n=== system\n" + reply.system)
    for role, parts in reply.messages:
        out(f"\n=== {role}\n" + "\n".join(parts))
    for image in reply.images:
        size = f"{image.width}×{image.height} px, {image.png_bytes} B PNG"
        out(f"\n[image sha256:{image.sha256}] {size}")
    properties = ", ".join(reply.json_schema.get("properties", {}))
    out(f"\n=== output schema {reply.schema_name} ({properties})")
    if args.body:
        if reply.body is None:
            out(f"\n({reply.provider} posts no request body)")
        else:
            out("\n=== request body\n" + json.dumps(reply.body, indent=1, ensure_ascii=False))
    return 0
