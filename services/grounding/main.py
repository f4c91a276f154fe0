"""Grounding service (the Vision Module, DESIGN §2–§3): lifted skill + observation → grounding.

It produces two stages. ``scene_facts``: as soon as an observation is committed, every
visible object measured from depth (:func:`common.lib.perception.scene_measure.
measure_scene`), for the Skill Generator and the Parameter Setter. ``grounding``: for every
pending work item it reads the run's lifted skill and its ``observation`` artifact (the one
every stage of the run shares; cached per run and version), grounds the requested features
with the configured backend (``grounding.backend``: ``geometric`` or ``vlm``), and commits
the ``grounding`` artifact — or an error record naming the features that failed (unknown
objects list the visible labels). Feedback addressed to the
grounding stage is applied as described in :mod:`services.grounding.vision`.

Keys: subscribes to ``run/*/*`` announcements and feedback through
:class:`~common.runtime.stage_worker.StageWorker`; serves ``svc/grounding/health``.
"""

from __future__ import annotations

from common.contracts.artifact import Artifact, ErrorRecord
from common.contracts.errors import Gta2Error, NotFoundError
from common.contracts.grounding import Grounding
from common.contracts.messages import (
    ArtifactAnnouncement,
    ArtifactReply,
    RegroundRequest,
    RoleInfo,
    WorkItem,
)
from common.contracts.skill import Decomposition, Goal, LiftedSkill
from common.contracts.stages import Stage
from common.lib.perception.scene_measure import measure_scene
from common.lib.providers.base import Provider
from common.lib.providers.config import POINTING_ROLE
from common.lib.providers.registry import make_provider
from common.runtime.bus import Bus
from common.runtime.lru import LruCache
from common.runtime.output import StageOutput
from common.runtime.scene_views import SceneViews
from common.runtime.service import StageService, run_service
from common.runtime.stage_worker import Process, ProducerClock, commit_reground
from common.runtime.store_client import StoreClient
from services.grounding.grounder import GroundingContext
from services.grounding.pointing import heuristic_pointing
from services.grounding.vision import VisionModule


class ObservationContexts:
    """Grounding contexts (observation + its point cloud), by (run id, observation version);
    the view of an observation is built when it is announced, while the agents still work."""

    def __init__(self, store: StoreClient, size: int, table_z_m: float = 0.0) -> None:
        self.views = SceneViews(store, size, table_z_m)
        self._cache: LruCache[tuple[str, int], GroundingContext] = LruCache(size)

    def context(self, run_id: str, version: int) -> GroundingContext:
        """A fresh context (no feedback overrides) sharing the cached cloud."""

        def build() -> GroundingContext:
            view = self.views.get(run_id, version)
            return GroundingContext(view.observation, scene=view.cloud)

        return self._cache.get_or_create((run_id, version), build).fresh()


class GroundingService(StageService):
    """Vision Module: grounds the features of lifted skills in the run's observation."""

    name = "grounding"
    stage = "grounding"

    def prepare(self, bus: Bus) -> None:
        config = self.settings.grounding
        provider: Provider | None = None
        if config.backend == "vlm":
            provider = make_provider(
                config.pointing, role=POINTING_ROLE, heuristic=heuristic_pointing, calls=self.store
            )
        self.vision = VisionModule(config, provider)
        self.cache = ObservationContexts(
            self.store, config.cache_observations, self.settings.robot.table_z_m
        )
        self.cache.views.warm()

    def stage_processes(self) -> dict[Stage, Process]:
        return {"scene_facts": self.measure, "grounding": self.process}

    def release(self) -> None:
        if self.vision.provider is not None:
            self.vision.provider.close()

    def roles(self) -> dict[str, RoleInfo]:
        provider = self.vision.provider
        if provider is None:
            return {"vision_module": RoleInfo(provider="geometric")}
        return {"vision_module": RoleInfo(provider="vlm"), POINTING_ROLE: provider.info()}

    def health_detail(self) -> dict[str, str]:
        return {"backend": self.vision.backend}

    def _previous(self, run_id: str) -> Grounding | None:
        try:
            content = self.store.read(run_id, "grounding").content
        except NotFoundError:
            return None
        return content if isinstance(content, Grounding) else None

    def on_announcement(self, announcement: ArtifactAnnouncement, key: str) -> None:
        """As every stage service; a new observation's view is built now, so grounding
        starts from it when the lifted skill arrives."""
        header = announcement.header
        if header.stage == "observation":
            self.cache.views.prefetch(header.run_id, header.version)
        super().on_announcement(announcement, key)

    def reground(self, request: RegroundRequest, _key: str) -> ArtifactReply:
        """Handler of ``svc/grounding/reground``: the run's grounding updated from a
        re-observation, committed with the request's mark; a feature that can no longer be
        found is an error record of the re-grounding (and the error reply)."""
        clock = ProducerClock(self.store)
        read = self.store.read
        lifted_artifact = read(request.run_id, "lifted_skill", request.lifted_skill)
        lifted = lifted_artifact.content
        previous_artifact = read(request.run_id, "grounding", request.grounding)
        previous = previous_artifact.content
        assert isinstance(lifted, LiftedSkill) and isinstance(previous, Grounding)
        inputs = {"lifted_skill": request.lifted_skill, "observation": request.observation}
        goals_all = self._goals(request.run_id, lifted_artifact)
        goals = {name: goals_all[name] for name in request.subtasks if name in goals_all}
        try:
            context = self.cache.context(request.run_id, request.observation)
            result = self.vision.reground(
                lifted,
                context,
                previous,
                request.features,
                keep_objects=request.keep_objects,
                made_from=previous_artifact.inputs["observation"],
                view=lambda version: self.cache.context(request.run_id, version),
                names=self.cache.context(request.run_id, self._names_view(previous_artifact)),
                goals=goals,
                watch={label for goal in goals_all.values() for label in (goal.object, goal.place)},
            )
        except Gta2Error as exc:
            self.store.commit_error(
                ErrorRecord(
                    run_id=request.run_id,
                    stage="grounding",
                    inputs=inputs,  # type: ignore[arg-type]
                    reground=request.mark,
                    code=exc.code,
                    reason=f"re-grounding before step {request.mark.step + 1}: {exc.message}",
                    retryable=True,
                    hint=exc.hint,
                    producer=self.producer,
                )
            )
            raise
        return commit_reground(
            self.store,
            stage="grounding",
            inputs=inputs,
            mark=request.mark,
            run_id=request.run_id,
            provenance=clock.provenance(self.producer, result),
            content=result.content,
        )

    def _goals(self, run_id: str, lifted: Artifact) -> dict[str, Goal]:
        """Subtask → goal, from the decomposition the lifted skill was made from."""
        version = lifted.inputs["decomposition"]
        decomposition = self.store.read(run_id, "decomposition", version).content
        assert isinstance(decomposition, Decomposition)
        return {s.name: s.goal for s in decomposition.subtasks if s.goal is not None}

    def _names_view(self, previous: Artifact) -> int:
        """The observation version the run's own grounding was made from: the skill's
        keypoint names were matched to its labels."""
        if previous.reground is None:
            return previous.inputs["observation"]
        return self.store.read(previous.run_id, "grounding").inputs["observation"]

    def measure(self, item: WorkItem) -> StageOutput:
        """The scene facts of one observation: every visible object's measurements."""
        view = self.cache.views.get(item.run_id, item.inputs["observation"])
        facts = measure_scene(view.cloud)
        self.log.info("measured %s for %s", facts.summary(), item.run_id)
        return StageOutput(content=facts, provider="geometric", model="object extents")

    def process(self, item: WorkItem) -> StageOutput:
        """Ground one work item (with its feedback, if any)."""
        lifted = self.store.read(item.run_id, "lifted_skill", item.inputs["lifted_skill"]).content
        assert isinstance(lifted, LiftedSkill)
        context = self.cache.context(item.run_id, item.inputs["observation"])
        feedback = item.feedback
        previous = None
        if feedback is not None and not feedback.retry:
            previous = self._previous(item.run_id)
        result = self.vision.ground(lifted, context, feedback=feedback, previous=previous)
        self.log.info(
            "grounded %d keypoints, %d axes for %s (%s)",
            len(result.grounding.keypoints),
            len(result.grounding.axes),
            item.run_id,
            result.provider,
        )
        return result


def main() -> int:
    """``python -m services.grounding``."""
    return run_service(GroundingService)
