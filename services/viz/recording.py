"""A run's rerun recording as a pure function of its records in the store.

:func:`write_recording` writes ``<recordings>/<run_id>.rrd`` (application ``gta2``, recording
id = run id) from a :class:`RunRecord`: the run detail and every artifact version, with the
blueprint of :mod:`services.viz.layout`. The file is renamed into place when complete and
dated by its newest record (:mod:`common.runtime.recordings`).

:class:`RunLogger` does the logging into any :class:`rerun.RecordingStream`; it remembers what
it logged, so the live stream calls :meth:`RunLogger.update` again and sends only what is new,
plus the executor's telemetry as it arrives.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import rerun_bindings

from common.contracts.artifact import Artifact
from common.contracts.grounding import Grounding
from common.contracts.messages import RunDetail, TelemetryBatch
from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation, Execution, Trajectory
from common.contracts.scene import MeasuredScene
from common.contracts.stages import STAGES, Stage
from common.runtime.recordings import newest_record_ns, partial_path, recording_path, to_ns
from services.viz import documents, layout, scene, trajectory
from services.viz import entities as ent
from services.viz.arm import ArmModel, load_arm

log = logging.getLogger(__name__)

APPLICATION_ID = "gta2"


@dataclass
class RunRecord:
    """Everything the store holds about one run: its detail and every artifact version."""

    detail: RunDetail
    artifacts: dict[tuple[Stage, int], Artifact]

    @property
    def run_id(self) -> str:
        """The run's id (= the recording id)."""
        return self.detail.run.run_id

    def ordered(self) -> list[Artifact]:
        """Every artifact, in pipeline order, oldest version first."""
        return sorted(self.artifacts.values(), key=lambda a: (STAGES.index(a.stage), a.version))

    def latest(self, stage: Stage) -> Artifact | None:
        """The newest version of a stage, if any (re-groundings made while a program ran
        aside)."""
        versions = [a for (s, _), a in self.artifacts.items() if s == stage and a.reground is None]
        return max(versions, key=lambda a: a.version) if versions else None

    def input_of(self, artifact: Artifact, stage: Stage) -> Artifact | None:
        """The version of ``stage`` that ``artifact`` was computed from (else the latest)."""
        version = artifact.inputs.get(stage)
        found = self.artifacts.get((stage, version)) if version is not None else None
        return found or self.latest(stage)


class RunLogger:
    """Logs one run into one recording stream; a second :meth:`update` logs only what is new."""

    def __init__(
        self, rec: rr.RecordingStream, *, max_points: int = 100_000, arm: ArmModel | None = None
    ) -> None:
        self.rec = rec
        self.max_points = max_points
        self.arm = arm
        self._arm_shown: set[int] = set()
        self._logged: set[tuple[Stage, int]] = set()
        self._errors_logged: dict[Stage, int] = {}
        self._canonical: dict[Stage, int] = {}
        self._grounding_entities: list[str] = []
        self._spans: dict[int, tuple[float, float]] = {}
        self._last_step: dict[int, int | None] = {}
        self._started = False

    # --- layout -------------------------------------------------------------------------
    def blueprint(self, record: RunRecord) -> rrb.Blueprint:
        """The layout for what ``record`` holds (a tab per stage version)."""
        pages = [(a.stage, a.version) for a in record.ordered()]
        error_stages = [s for s in STAGES if any(e.stage == s for e in record.detail.errors)]
        execution = record.latest("execution")
        timeline = ent.timeline(execution.version) if execution is not None else None
        return layout.blueprint(pages, error_stages, timeline)

    # --- records ------------------------------------------------------------------------
    def update(self, record: RunRecord) -> bool:
        """Log what is new in ``record``; True if the set of documents changed."""
        if not self._started:
            self.rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            self._started = True
        self.rec.log(
            ent.RUN,
            rr.TextDocument(
                documents.run_document(record.detail), media_type=rr.MediaType.MARKDOWN
            ),
            static=True,
        )
        changed = False
        for artifact in record.ordered():
            key = (artifact.stage, artifact.version)
            if key not in self._logged:
                self._log_artifact(artifact, record)
                self._logged.add(key)
                changed = True
        changed |= self._log_errors(record)
        return changed

    def _document(self, path: str, text: str) -> None:
        self.rec.log(path, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def _is_new_latest(self, artifact: Artifact, record: RunRecord) -> bool:
        latest = record.latest(artifact.stage)
        newest = latest is not None and latest.version == artifact.version
        if newest and self._canonical.get(artifact.stage, 0) < artifact.version:
            self._canonical[artifact.stage] = artifact.version
            return True
        return False

    def _log_artifact(self, artifact: Artifact, record: RunRecord) -> None:
        self._document(
            ent.stage_document(artifact.stage, artifact.version),
            documents.stage_document(artifact, record.detail),
        )
        content = artifact.content
        latest = self._is_new_latest(artifact, record)
        if isinstance(content, Observation) and latest:
            scene.log_observation(self.rec, content, self.max_points)
        elif artifact.stage == "grounding" and latest:
            observation = record.input_of(artifact, "observation")
            obs = observation.content if observation is not None else None
            logged = scene.log_grounding(
                self.rec, content, obs if isinstance(obs, Observation) else None
            )
            for path in set(self._grounding_entities) - set(logged):
                self.rec.log(path, rr.Clear(recursive=False), static=True)
            self._grounding_entities = logged
        elif isinstance(content, MeasuredScene) and latest:
            scene.log_scene_facts(self.rec, content)
        elif isinstance(content, Execution):
            self._log_execution(artifact.version, content, record)
        elif isinstance(content, Evaluation):
            self._log_evaluation(artifact, content, record, latest)

    def _log_execution(self, version: int, execution: Execution, record: RunRecord) -> None:
        samples = execution.trajectory
        if samples is None or len(samples.time_s) == 0:
            return
        timeline = ent.timeline(version)
        names = _step_names(record, execution)
        trajectory.series_styles(self.rec, list(samples.errors))
        if version not in self._spans:
            trajectory.log_samples(self.rec, samples, timeline, names)
            self._log_arm(version, samples)
        else:  # the live stream showed [low, high] already: send what came before and after
            low, high = self._spans[version]
            time_s = np.asarray(samples.time_s, dtype=np.float64)
            trajectory.log_samples(self.rec, samples, timeline, names, keep=time_s < low)
            trajectory.log_samples(
                self.rec,
                samples,
                timeline,
                names,
                keep=time_s > high,
                previous_step=self._last_step.get(version),
            )
            self._log_arm(version, samples, keep=(time_s < low) | (time_s > high))
        trajectory.log_path(self.rec, samples, timeline)
        self._log_regroundings(timeline, execution, record)

    def _log_arm(self, version: int, samples: Trajectory, keep: np.ndarray | None = None) -> None:
        """The arm's poses of ``samples`` on execution ``version``'s timeline."""
        if self.arm is None:
            return
        first = version not in self._arm_shown
        self.arm.log(self.rec, samples, ent.timeline(version), first=first, keep=keep)
        self._arm_shown.add(version)

    def _log_regroundings(self, timeline: str, execution: Execution, record: RunRecord) -> None:
        """Each keypoint a re-grounding moved, where it was found, at the robot time of its
        re-observation."""
        for point in execution.regroundings:
            grounding = record.artifacts.get(("grounding", point.grounding))
            if grounding is None or not point.moved_m:
                continue
            assert isinstance(grounding.content, Grounding)
            self.rec.set_time(timeline, duration=point.time_s)
            for name in sorted(point.moved_m):
                keypoint = grounding.content.keypoints.get(name)
                if keypoint is None:
                    continue
                self.rec.log(
                    ent.regrounded_keypoint(name),
                    rr.Points3D(
                        [keypoint.position],
                        labels=[f"{name} (re-grounded, moved {point.moved_m[name] * 100:.1f} cm)"],
                        radii=scene.KEYPOINT_RADIUS_M,
                    ),
                )
            self.rec.reset_time()

    def _log_evaluation(
        self, artifact: Artifact, evaluation: Evaluation, record: RunRecord, latest: bool
    ) -> None:
        execution = record.input_of(artifact, "execution")
        if execution is not None:
            content = execution.content
            samples = content.trajectory
            end_s = (
                float(samples.time_s[-1])
                if samples is not None and len(samples.time_s)
                else float(content.sim_time_s)
            )
            self.rec.send_columns(
                ent.SUCCESS,
                indexes=[rr.TimeColumn(ent.timeline(execution.version), duration=[end_s])],
                columns=rr.Scalars.columns(scalars=[1.0 if evaluation.success else 0.0]),
            )
            self.rec.log(
                ent.SUCCESS, rr.SeriesPoints(names="success", marker_sizes=6.0), static=True
            )
        if latest:
            self._document(ent.EVALUATION, documents.evaluation_document(artifact))

    def _log_errors(self, record: RunRecord) -> bool:
        changed = False
        for stage in STAGES:
            errors = [e for e in record.detail.errors if e.stage == stage]
            if errors and self._errors_logged.get(stage) != len(errors):
                self._document(ent.stage_errors(stage), documents.errors_document(stage, errors))
                changed |= stage not in self._errors_logged
                self._errors_logged[stage] = len(errors)
        return changed

    # --- live telemetry -----------------------------------------------------------------
    def telemetry(self, batch: TelemetryBatch) -> None:
        """Send a live slice of executor samples on its execution version's timeline."""
        samples = batch.samples
        if len(samples.time_s) == 0:
            return
        version = batch.attempt
        low, high = float(np.min(samples.time_s)), float(np.max(samples.time_s))
        if version in self._spans:
            old_low, old_high = self._spans[version]
            low, high = min(low, old_low), max(high, old_high)
        else:
            trajectory.series_styles(self.rec, list(samples.errors))
        self._spans[version] = (low, high)
        self._last_step[version] = trajectory.log_samples(
            self.rec,
            samples,
            ent.timeline(version),
            batch.step_names,
            previous_step=self._last_step.get(version),
        )
        self._log_arm(version, samples)


def _step_names(record: RunRecord, execution: Execution) -> list[str]:
    names = [s.name for s in sorted(execution.steps, key=lambda s: s.index)]
    program = record.latest("program")
    if program is not None and len(program.content.steps) > len(names):
        names = [s.name for s in program.content.steps]
    return names


def _finish(rec: rr.RecordingStream) -> None:
    # Leaving the context finalizes file sinks (footer written, file closed).
    with rec:
        pass


def release_dropped_recordings() -> None:
    """Free the native side of every recording stream no Python object refers to any more.

    rerun-sdk 0.41 keeps a dropped stream's threads and buffered data until an orphan sweep
    that flushes first, which its destructor does not run: two threads and 2–10 MB per
    recording, which grew the viz service from 0.5 to 3.9 GB over 300 runs.
    """
    rerun_bindings.flush_and_cleanup_orphaned_recordings()


def write_recording(
    record: RunRecord,
    directory: Path,
    *,
    max_points: int = 100_000,
    robot_description: Path | None = None,
) -> Path:
    """Write the run's recording from scratch and move it into place; returns its path.
    ``robot_description``: the arm's file (None: the simulated arm's)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = recording_path(directory, record.run_id)
    partial = partial_path(directory, record.run_id)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=record.run_id, send_properties=False)
    logger = RunLogger(rec, max_points=max_points, arm=load_arm(robot_description))
    try:
        rec.set_sinks(rr.FileSink(partial), default_blueprint=logger.blueprint(record))
        rec.send_recording_name(f"{record.run_id}: {record.detail.run.request.instruction}")
        rec.send_recording_start_time_nanos(to_ns(record.detail.run.created_at))
        logger.update(record)
        _finish(rec)
        newest = newest_record_ns(record.detail)
        os.utime(partial, ns=(newest, newest))
        os.replace(partial, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            partial.unlink()
        del logger, rec
        gc.collect()  # the logger and its stream refer to each other
        release_dropped_recordings()
    return path
