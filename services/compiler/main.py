"""Compiler service: lifted skill + parameters + grounding → program (DESIGN §2, §9).

Deterministic and without any model: for every pending ``program`` work item it reads the
three input artifacts at the versions the store names, compiles them with
:func:`~services.compiler.compile.compile_program` against the settings' safety envelope, and
commits the program. A program the compiler rejects becomes an error record naming the
controller, the value and the limit.
"""

from __future__ import annotations

from typing import Any

from common.contracts.grounding import Grounding
from common.contracts.messages import ArtifactReply, CompileRequest, RoleInfo, WorkItem
from common.contracts.skill import LiftedSkill, ParameterAssignment
from common.runtime.output import StageOutput
from common.runtime.service import StageService, run_service
from common.runtime.stage_worker import ProducerClock, commit_reground
from services.compiler.compile import compile_program


class CompilerService(StageService):
    """Compiles grounded skills into validated, fully numeric programs."""

    name = "compiler"
    stage = "program"

    def worker_options(self) -> dict[str, Any]:
        return {"attempts": 1}  # deterministic: a failure would fail again

    def roles(self) -> dict[str, RoleInfo]:
        return {"compiler": RoleInfo(provider="deterministic")}

    def process(self, item: WorkItem) -> StageOutput:
        return self._compiled(item.run_id, item.inputs)

    def _compiled(self, run_id: str, inputs: dict[str, int]) -> StageOutput:
        read = self.store.read
        lifted = read(run_id, "lifted_skill", inputs["lifted_skill"]).content
        parameters = read(run_id, "parameters", inputs["parameters"]).content
        grounding = read(run_id, "grounding", inputs["grounding"]).content
        assert isinstance(lifted, LiftedSkill)
        assert isinstance(parameters, ParameterAssignment)
        assert isinstance(grounding, Grounding)
        program = compile_program(lifted, parameters, grounding, self.settings.safety)
        return StageOutput(content=program, provider="compiler")

    def compile(self, request: CompileRequest, _key: str) -> ArtifactReply:
        """Handler of ``svc/compiler/compile``: the program of a re-grounding, committed
        with the request's mark (a rejected program is the error reply)."""
        clock = ProducerClock(self.store)
        inputs = {
            "lifted_skill": request.lifted_skill,
            "parameters": request.parameters,
            "grounding": request.grounding,
        }
        output = self._compiled(request.run_id, inputs)
        return commit_reground(
            self.store,
            stage="program",
            inputs=inputs,
            mark=request.mark,
            run_id=request.run_id,
            provenance=clock.provenance(self.producer, output),
            content=output.content,
        )


def main() -> int:
    """``python -m services.compiler``."""
    return run_service(CompilerService)
