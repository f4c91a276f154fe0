"""Agents service: the Task Decomposer, Skill Generator and Parameter Setter (DESIGN §2–§3).

Each hosted role is a :class:`~common.runtime.stage_worker.StageWorker` producing its stage from its
input artifacts with its own provider (``settings.agents.<role>``: heuristic, anthropic,
openai, gemini or replay), so one process can host every role or one role only (``--roles``). Per
work item:

* no feedback, or ``retry`` → the role's provider computes the output from scratch;
* ``text`` feedback → the provider revises the role's latest output with the text
  (:func:`services.agents.prompting.build_request` with ``previous`` and ``feedback``);
* ``edit`` feedback → :func:`common.lib.edits.apply_edit` patches the latest output; no
  provider call.

Observations are read once per (run, version) and shared by the roles
(:class:`~common.runtime.scene_views.SceneViews`). Keys: ``manifest.toml`` beside this module.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Mapping
from typing import Any

from common.contracts.errors import ConfigError, NotFoundError, did_you_mean
from common.contracts.messages import (
    PromptQuery,
    PromptReply,
    RoleInfo,
    WorkItem,
)
from common.contracts.skill import LiftedSkill
from common.contracts.stages import Stage
from common.lib.edits import apply_edit
from common.lib.providers.base import Provider
from common.lib.providers.config import role_settings
from common.lib.providers.replay import CallSource
from common.lib.providers.retry import ChatProvider
from common.runtime.bus import Bus
from common.runtime.output import StageOutput
from common.runtime.scene_views import SceneViews
from common.runtime.service import WorkerHost, run_service
from common.runtime.settings import Settings
from common.runtime.stage_worker import StageWorker
from common.runtime.store_client import StoreClient
from services.agents.heuristic import HEURISTICS
from services.agents.heuristic.parameter_setter import naming_rule
from services.agents.prompting import AgentInputs, append_steps, build_request, render_prompt
from services.agents.roles import ROLES, RoleSpec, role_provider


def parse_roles(text: str | None) -> tuple[str, ...]:
    """``"task_decomposer,parameter_setter"`` → those roles (all when empty)."""
    if not text:
        return tuple(ROLES)
    roles = tuple(dict.fromkeys(r.strip() for r in text.split(",") if r.strip()))
    unknown = [r for r in roles if r not in ROLES]
    if unknown:
        raise ConfigError(f"unknown role(s) {', '.join(unknown)}" + did_you_mean(unknown[0], ROLES))
    return roles


class AgentRole:
    """One hosted role: its provider and how it turns a work item into its stage output."""

    def __init__(self, spec: RoleSpec, provider: Provider, service: AgentsService) -> None:
        self.spec = spec
        self.provider = provider
        self.service = service
        self.completions = 0  # provider completions made by this role (shown in health)

    def _inputs(self, item: WorkItem) -> AgentInputs:
        return self.inputs_at(item.run_id, item.request.instruction, item.inputs)

    def inputs_at(
        self, run_id: str, instruction: str, versions: Mapping[Stage, int]
    ) -> AgentInputs:
        """The role's inputs from the given versions of its input stages."""
        view = self.service.views.get(run_id, versions["observation"])

        def read(stage: Stage) -> Any:
            if stage not in versions:
                return None
            return self.service.store.read(run_id, stage, versions[stage]).content

        return AgentInputs(
            naming=self.service.naming if self.spec.name == "skill_generator" else "",
            instruction=instruction,
            observation=view.observation,
            decomposition=read("decomposition"),
            lifted_skill=read("lifted_skill"),
            safety=self.service.settings.safety,
            scene=view.cloud,
            scene_facts=read("scene_facts"),
        )

    def asks_per_subtask(self) -> bool:
        """True when this Skill Generator asks one request per subtask: set so, and on a
        language model (rules write every step at once)."""
        return (
            self.spec.name == "skill_generator"
            and self.service.settings.agents.skill_generator_requests == "per_subtask"
            and isinstance(self.provider, ChatProvider)
        )

    def _per_subtask(self, inputs: AgentInputs) -> StageOutput:
        """One request per subtask, each with the steps already written (the paper's way)."""
        assert inputs.decomposition is not None
        written: LiftedSkill | None = None
        calls = []
        for index in range(len(inputs.decomposition.subtasks)):
            ask = dataclasses.replace(inputs, subtask=index, written=written)
            self.completions += 1
            completion = self.provider.complete(build_request(self.spec.name, ask))
            calls.extend(completion.calls)
            written = append_steps(written, completion.value)
        return StageOutput(
            content=written,
            provider=completion.provider,
            model=completion.model,
            calls=calls,
        )

    def process(self, item: WorkItem) -> StageOutput:
        """The stage output for one work item (see the module docstring)."""
        feedback = item.feedback
        inputs = self._inputs(item)
        if feedback is not None and feedback.edit:
            previous = self.service.store.read(item.run_id, self.spec.stage).content
            lifted = inputs.lifted_skill if isinstance(inputs.lifted_skill, LiftedSkill) else None
            edited = apply_edit(previous, feedback.edit, lifted=lifted)
            return StageOutput(content=edited, provider="edit", model="structured edit")
        if feedback is not None and feedback.text:
            previous = self.service.store.read(item.run_id, self.spec.stage).content
            inputs = dataclasses.replace(inputs, previous=previous, feedback=feedback.text)
        elif self.asks_per_subtask():
            return self._per_subtask(inputs)
        self.completions += 1
        completion = self.provider.complete(build_request(self.spec.name, inputs))
        return StageOutput(
            content=completion.value,
            provider=completion.provider,
            model=completion.model,
            calls=completion.calls,
        )


class AgentsService(WorkerHost):
    """Hosts the language-agent roles, each with its own provider."""

    name = "agents"

    def __init__(
        self, settings: Settings, instance: str | None = None, roles: tuple[str, ...] = ()
    ) -> None:
        super().__init__(settings, instance)
        self.role_names = roles or tuple(ROLES)
        self.hosted: dict[str, AgentRole] = {}
        self.workers: list[StageWorker] = []
        self.providers: dict[str, Provider] = {}
        setter = role_settings(settings, "parameter_setter").provider
        self.naming = naming_rule() if setter == "heuristic" else ""
        """The placeholder naming rule a rule-based Parameter Setter needs (see
        :func:`services.agents.heuristic.parameter_setter.naming_rule`)."""

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--roles",
            help="comma-separated roles to host (default: all of "
            + ", ".join(ROLES)
            + "); run one process per role with one role each",
        )

    @classmethod
    def from_arguments(cls, settings: Settings, args: argparse.Namespace) -> AgentsService:
        roles = parse_roles(args.roles)
        service = cls(settings, instance=args.instance, roles=roles)
        service.build_providers(calls=None)
        return service

    def build_providers(self, calls: CallSource | None) -> None:
        """Build every hosted role's provider; a misconfigured one is a ConfigError now.

        Replay roles need the store (``calls``): without it they are only checked."""
        for role in self.role_names:
            if role in self.providers:
                continue
            config = role_settings(self.settings, role)
            if config.provider == "replay" and calls is None:
                if not config.replay_run:
                    role_provider(role, self.settings, heuristic=HEURISTICS[role])  # raises
                continue
            self.providers[role] = role_provider(
                role, self.settings, heuristic=HEURISTICS[role], calls=calls
            )

    def setup(self, bus: Bus) -> None:
        self.store = StoreClient(bus)
        self.views = SceneViews(
            self.store, self.settings.agents.cache_observations, self.settings.robot.table_z_m
        )
        self.views.warm()
        self.build_providers(calls=self.store)
        for role in self.role_names:
            spec = ROLES[role]
            hosted = AgentRole(spec, self.providers[role], self)
            worker = StageWorker(
                stage=spec.stage,
                bus=bus,
                store=self.store,
                process=hosted.process,
                producer=f"agents/{role}/{self.instance}",
                max_repairs=self.settings.agents.max_repairs,
            )
            self.hosted[role] = hosted
            self.workers.append(worker)
            worker.start()
        self.log.info(
            "hosting %s",
            ", ".join(f"{r} ({h.provider.info().provider})" for r, h in self.hosted.items()),
        )

    def teardown(self) -> None:
        self.stop_workers()
        for hosted in self.hosted.values():
            hosted.provider.close()

    def roles(self) -> dict[str, RoleInfo]:
        return {role: hosted.provider.info() for role, hosted in self.hosted.items()}

    def prompt(self, query: PromptQuery, _key: str) -> PromptReply:
        """Handler of ``svc/agents/prompt``: the request a hosted role's provider is sent for
        a run (see :class:`~common.contracts.messages.PromptQuery`)."""
        hosted = self.hosted.get(query.role)
        if hosted is None:
            raise NotFoundError(
                f"role {query.role!r} is not hosted by agents/{self.instance}"
                + did_you_mean(query.role, self.hosted)
            )
        stage = hosted.spec.stage
        detail = self.store.run(query.run_id)
        chain = [h for h in detail.artifacts if h.reground is None]
        all_answers = [h for h in chain if h.stage == stage]
        answers = all_answers
        if query.version is not None:
            answers = [h for h in all_answers if h.version == query.version]
            if not answers:
                raise NotFoundError(f"run {query.run_id} has no {stage} v{query.version}")
        latest = {h.stage: h.version for h in chain}
        answer = answers[-1] if answers else None
        versions = (
            dict(answer.inputs)
            if answer
            else {s: latest[s] for s in hosted.spec.inputs if s in latest}
        )
        missing = [s for s in hosted.spec.inputs if s not in versions]
        if missing:
            raise NotFoundError(
                f"run {query.run_id} has no {', '.join(missing)} yet: the {hosted.spec.title} "
                "has nothing to be asked from"
            )
        instruction = self.store.read(query.run_id, "request").content.instruction
        inputs = hosted.inputs_at(query.run_id, instruction, versions)
        feedback = {f.id: f for f in detail.feedback}
        refined = feedback.get(answer.feedback_id) if answer and answer.feedback_id else None
        if refined is not None and refined.text:
            before = [h.version for h in all_answers if h.version < answer.version]
            if before:
                previous = self.store.read(query.run_id, stage, before[-1]).content
                inputs = dataclasses.replace(inputs, previous=previous, feedback=refined.text)
        return render_prompt(build_request(hosted.spec.name, inputs), hosted.provider, versions)

    def health_detail(self) -> dict[str, str]:
        """``calls.<role>``: provider completions since start (edits make none)."""
        return {f"calls.{role}": str(h.completions) for role, h in self.hosted.items()}


def main() -> int:
    """``python -m services.agents``."""
    return run_service(AgentsService)
