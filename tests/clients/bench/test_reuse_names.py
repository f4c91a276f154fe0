"""The skills a bench saves for its reuse trials: one per task, whatever the bench's name."""

from __future__ import annotations

import argparse

from clients.bench.cli import _name, reuse_skill_name
from clients.bench.one_success import skill_name
from common.contracts.messages import SkillSave

TASKS = "ball_basket,close_drawer,microwave,erase_scribble"


def test_every_task_of_a_long_named_bench_saves_its_own_skill():
    args = argparse.Namespace(
        name=None,
        tasks=TASKS,
        condition="realistic",
        seeds="1000-1019",
        trials=1,
        refine=0,
        perturb=False,
        regrounding=None,
        protocol="one-success",
        calibrate=999,
    )
    bench = _name(args)
    assert len(bench) > 60  # the names of its tasks' skills differ only past 60 characters
    assert bench.endswith("_one-success-c999")
    for naming in (reuse_skill_name, skill_name):
        names = {naming(bench, "realistic", task) for task in TASKS.split(",")}
        assert len(names) == 4
        for name in names:
            SkillSave(run_id="r", name=name)  # a name the store accepts
