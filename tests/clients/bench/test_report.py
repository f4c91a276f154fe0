"""Benchmark bookkeeping: seeds, resumable logs, attribution rules, the report files."""

from __future__ import annotations

import argparse
import json
from datetime import timedelta

import pytest
from PIL import Image

from clients.bench.attribution import attribute
from clients.bench.cli import agent_roles
from clients.bench.report import write_report
from clients.bench.trials import (
    ResultLog,
    Round,
    TrialResult,
    parse_conditions,
    parse_modes,
    parse_seeds,
    plan,
)
from common.contracts.artifact import ErrorRecord
from common.contracts.messages import RunDetail, RunInfo
from common.contracts.outcome import Evaluation, Execution, StepOutcome
from common.contracts.perturbations import SUITE
from common.contracts.tasks import TASKS
from tests.support import samples


def test_seed_specs():
    assert parse_seeds("1000-1003") == [1000, 1001, 1002, 1003]
    assert parse_seeds("5, 7,9-10") == [5, 7, 9, 10]


def result(task, seed, *outcomes, kind="task", condition="ideal"):
    rounds = [
        Round(
            round=i,
            success=ok,
            status="completed",
            failure_stage=None if ok else "goal_not_reached",
        )
        for i, ok in enumerate(outcomes)
    ]
    return TrialResult(
        task=task,
        seed=seed,
        trial=0,
        instruction="x",
        run_id=f"r{seed}",
        robot_id="sim0",
        rounds=rounds,
        submit_to_program_s=1.5,
        wall_s=20.0,
        sim_time_s=30.0,
        execution_wall_s=6.0,
        overhead_s=0.5,
        kind=kind,
        condition=condition,
    )


def test_result_log_round_trips_and_resumes(tmp_path):
    log = ResultLog(tmp_path / "trials.jsonl")
    log.append(result("ball_basket", 1, True))
    log.append(result("ball_basket", 2, False, True))
    loaded = log.load()
    assert set(loaded) == {"task:ideal:ball_basket/1/0", "task:ideal:ball_basket/2/0"}
    assert loaded["task:ideal:ball_basket/2/0"].success_within(1)
    assert not loaded["task:ideal:ball_basket/2/0"].zero_shot_success


def test_conditions_parse_in_the_reports_order_and_name_the_choices():
    assert parse_conditions("realistic") == ("realistic",)
    assert parse_conditions("ideal,realistic") == ("realistic", "ideal")
    assert parse_conditions("both") == ("realistic", "ideal")
    with pytest.raises(ValueError, match="choose from realistic, ideal or both"):
        parse_conditions("noisy")


def test_a_plan_covers_each_condition_and_keys_keep_them_apart():
    tasks = [TASKS["ball_basket"], TASKS["pour"]]
    trials = plan(tasks, [1, 2], 1, ("realistic", "ideal"))
    assert len(trials) == 8 and len({t.key for t in trials}) == 8
    assert {t.condition for t in trials} == {"realistic", "ideal"}


def detail_with(errors=()):
    info = RunInfo(
        run_id="r1",
        request=samples.request(),
        created_at=samples.NOW,
        status="error" if errors else "completed",
    )
    return RunDetail(
        run=info, artifacts=[samples.header("decomposition")], errors=list(errors), feedback=[]
    )


def test_attribution_follows_the_artifacts():
    later = samples.NOW + timedelta(seconds=5)
    grounding = ErrorRecord(
        run_id="r1", stage="grounding", code="grounding", reason="no object 'mug'", created_at=later
    )
    assert attribute(detail_with([grounding]), None, None).stage == "vision"
    unmeasured = grounding.model_copy(update={"stage": "scene_facts", "code": "internal"})
    assert attribute(detail_with([unmeasured]), None, None).stage == "vision"
    unsafe = ErrorRecord(
        run_id="r1",
        stage="program",
        code="unsafe",
        reason="offset 2.0 m leaves the workspace",
        created_at=later,
    )
    assert attribute(detail_with([unsafe]), None, None).stage == "parameter_setter"
    timeout = Execution(
        status="failed",
        robot_id="sim0",
        reason="step 2 timed out",
        steps=[StepOutcome(index=1, name="descend", status="timeout", duration_s=9.0)],
    )
    got = attribute(detail_with(), timeout, Evaluation(success=False, predicate="p"))
    assert got.stage == "execution" and "descend timeout" in got.reason
    clean = Execution(status="completed", robot_id="sim0")
    assert (
        attribute(detail_with(), clean, Evaluation(success=False, predicate="ball in basket")).stage
        == "goal_not_reached"
    )
    assert attribute(detail_with(), clean, Evaluation(success=True, predicate="p")) is None


def test_report_has_the_table_attribution_chart_and_figures(tmp_path):
    results = [
        result("ball_basket", 1, True),
        result("ball_basket", 2, False, True),
        result("pour", 1, False, False),
        result("ball_basket", 9, True, kind="reuse"),
    ]
    path = write_report(results, tmp_path, rounds=1, title="unit")
    text = path.read_text()
    assert "| Ball → basket | 2 | 50% | 100% | 85% | 90% |" in text
    assert "| Pour | 1 | 0% | 0% | 55% | 80% |" in text
    assert "**average** | 3 | **25.0%** | 50.0%" in text
    assert "goal_not_reached" in text and "reuse → program: median 1.50 s" in text
    assert "executor real-time factor" in text and "5.00×" in text
    with Image.open(tmp_path / "success.png") as image:
        assert image.size[0] > 600
    assert (tmp_path / "report.json").stat().st_size > 0
    # the paper's attribution figure: failures per round by the stage blamed (reuse apart)
    assert "| zero-shot | 0 | 0 | 0 | 0 | 0 | 2 | 0 |" in text
    assert "| after 1 | 0 | 0 | 0 | 0 | 0 | 1 | 0 |" in text
    with Image.open(tmp_path / "attribution.png") as image:
        assert image.size[0] > 400
    by_round = json.loads((tmp_path / "report.json").read_text())["attribution_by_round"]
    assert by_round == {"ideal": [{"goal_not_reached": 2}, {"goal_not_reached": 1}]}


def test_report_puts_the_two_conditions_side_by_side(tmp_path):
    results = [
        result("ball_basket", 1, True, condition="realistic"),
        result("ball_basket", 2, False, condition="realistic"),
        result("ball_basket", 1, True, condition="ideal"),
        result("ball_basket", 2, True, condition="ideal"),
    ]
    text = write_report(results, tmp_path, rounds=0, title="both").read_text()
    head = next(line for line in text.splitlines() if line.startswith("| task |"))
    assert head.index("realistic zero-shot") < head.index("ideal zero-shot")
    assert "| Ball → basket | 2 | 50% | 2 | 100% | 85% | 90% |" in text
    assert "### realistic" in text and "### ideal" in text
    assert "- realistic `ball_basket` seed 2" in text
    with Image.open(tmp_path / "success.png") as image:
        assert image.size[0] > 600


def test_report_gives_grounding_error_per_condition_and_type(tmp_path):
    realistic = result("ball_basket", 1, True, condition="realistic")
    realistic.grounding_error = {
        "keypoint_error_m/body_center/ball_body_center": 0.004,
        "keypoint_error_m/rim_center/basket_rim_center": 0.012,
        "axis_error_deg/surface_normal/surface_normal(x)": 3.0,
    }
    ideal = result("ball_basket", 1, True, condition="ideal")
    ideal.grounding_error = {"keypoint_error_m/body_center/ball_body_center": 0.001}
    text = write_report([realistic, ideal], tmp_path, rounds=0, title="g").read_text()
    assert "| realistic | keypoint | all | 2 | 8.0 mm | 12.0 mm |" in text
    assert "| realistic | keypoint | rim_center | 1 | 12.0 mm | 12.0 mm |" in text
    assert "| realistic | axis | surface_normal | 1 | 3.0 deg | 3.0 deg |" in text
    assert "| ideal | keypoint | all | 1 | 1.0 mm | 1.0 mm |" in text


def test_a_perturbed_plan_runs_each_disturbance_in_each_mode_side_by_side():
    modes = parse_modes("subtask,off")
    assert modes == ("off", "subtask")
    with pytest.raises(ValueError, match="choose from off, subtask"):
        parse_modes("always")
    trials = plan([], [1, 2], 1, ("realistic",), modes=modes, perturbations=SUITE[:2])
    assert len(trials) == 2 * 2 * 2 and len({t.key for t in trials}) == 8
    assert {(t.task, t.perturbation) for t in trials} == {
        ("ball_basket", "basket_moved"),
        ("ball_basket", "ball_nudged"),
    }
    assert trials[0].key == "realistic:ball_basket/1/0+basket_moved@off"


def test_report_sets_the_modes_side_by_side_and_the_perturbations_apart(tmp_path):
    def run(seed, ok, mode, disturbance=None):
        made = result("ball_basket", seed, ok, condition="realistic")
        made.regrounding, made.perturbation = mode, disturbance
        made.regrounding_latency_s = [0.2, 0.4] if mode == "subtask" else []
        made.regrounding_split_s = [
            {"observe": 0.1, "ground": seconds / 2} for seconds in made.regrounding_latency_s
        ]
        return made

    results = [
        run(1, True, "off"),
        run(1, True, "subtask"),
        run(1, False, "off", "basket_moved"),
        run(1, True, "subtask", "basket_moved"),
        run(2, True, "subtask", "basket_moved"),
    ]
    text = write_report(results, tmp_path, rounds=0, title="modes").read_text()
    head = next(line for line in text.splitlines() if line.startswith("| task |"))
    assert "realistic · re-grounding off" in head and "realistic · re-grounding subtask" in head
    assert "| basket_moved | ball_basket | 0 (1) | 100 (2) |" in text
    assert "| **all** | | **0.0** (1) | **100.0** (2) |" in text
    assert "median 0.30 s" in text and "6 points" in text
    assert "; observe 0.10 s; ground 0.15 s (medians of each part)" in text


def test_report_names_each_agent_role_s_provider(tmp_path, monkeypatch):
    monkeypatch.setenv("GTA2_AGENTS__SKILL_GENERATOR__BASE_URL", "http://127.0.0.1:8123")
    args = argparse.Namespace(
        use_running=False,
        provider=["skill_generator=anthropic"],
        model=["skill_generator=claude-test"],
    )
    roles = agent_roles(args)
    assert roles == {
        "task_decomposer": "heuristic",
        "skill_generator": "anthropic (claude-test) at http://127.0.0.1:8123",
        "parameter_setter": "heuristic",
    }
    path = write_report(
        [result("ball_basket", 1, True)], tmp_path, rounds=0, title="r", roles=roles
    )
    assert (
        "Agents: task_decomposer heuristic; skill_generator anthropic (claude-test) at "
        "http://127.0.0.1:8123; parameter_setter heuristic." in path.read_text()
    )
    assert json.loads((tmp_path / "report.json").read_text())["roles"] == roles


def test_the_one_success_protocol_sets_its_column_beside_zero_shot(tmp_path):
    def of(kind, task, seed, *outcomes):
        made = result(task, seed, *outcomes, kind=kind, condition="realistic")
        for attempt in made.rounds[1:]:
            attempt.feedback = "parameters: slower"
        return made

    results = [
        of("task", "ball_basket", 1, False),
        of("task", "ball_basket", 2, True),
        of("calibration", "ball_basket", 0, False, True),  # its first success after a round
        of("one_success", "ball_basket", 1, True),
        of("one_success", "ball_basket", 2, True),
        of("task", "pour", 1, True),
        of("task", "pour", 2, False),
        of("calibration", "pour", 0, False, False, False, False),  # never: no skill saved
    ]
    text = write_report(results, tmp_path, rounds=0, title="one-success").read_text()
    assert "| task | trials | gta2 zero-shot | gta2 one-success | paper zero-shot†" in text
    assert "| Ball → basket | 2 | 50% | 100% | 85% | 90% |" in text
    assert "| Pour | 2 | 50% | 0% | 55% | 80% |" in text
    assert "| **average** | 4 | **50.0%** | **50.0%** |" in text
    assert "| Ball → basket | realistic | 0 | after 1 round | parameters: slower |" in text
    assert "| Pour | realistic | 0 | never (goal_not_reached: ) |" in text
