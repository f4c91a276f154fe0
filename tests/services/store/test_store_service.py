"""The store service as a separate process over real Zenoh: commits, announcements, pending
work, skills, bad input, and durability under kill -9."""

from __future__ import annotations

import signal
import sqlite3
import threading

import pytest
import zenoh

from common.contracts import codec
from common.contracts.artifact import Feedback, TaskRequest
from common.contracts.errors import RemoteError
from common.contracts.messages import ArtifactAnnouncement, Empty, Health, SkillSave
from common.contracts.skill import Decomposition, Subtask
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import play_robot, wait_alive, wait_for


def test_submit_commit_announce_read_pending(deployment, store):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        announced: list[ArtifactAnnouncement] = []
        bus.subscribe(
            bus.keys.run_stages(), lambda m, _k: announced.append(m), ArtifactAnnouncement
        )
        run_id = client.submit(samples.request())
        wait_for(
            lambda: any(a.header.stage == "request" for a in announced), 10, "request announcement"
        )
        assert [i.run_id for i in client.pending("observation", robot_id="sim0")] == [run_id]
        assert client.pending("observation", robot_id="other") == []

        reply = samples.committed(client, run_id, "observation", samples.observation_sample())
        assert reply.created and reply.header.version == 1
        wait_for(
            lambda: any(a.header.stage == "observation" for a in announced),
            10,
            "observation announcement",
        )
        assert client.read(run_id, "observation").content == samples.observation_sample()
        work = client.pending("decomposition", run_id=run_id)
        assert [(w.run_id, w.inputs) for w in work] == [(run_id, {"request": 1, "observation": 1})]
        assert work[0].request.instruction == samples.request().instruction
        assert client.run(run_id).run.status == "running"


def test_feedback_is_acknowledged_and_announced(deployment, store):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        got: list[Feedback] = []
        bus.subscribe(bus.keys.run_feedback_announcements(), lambda m, _k: got.append(m), Feedback)
        run_id = client.submit(samples.request())
        samples.committed(client, run_id, "observation", samples.observation_sample())
        with pytest.raises(RemoteError, match="no decomposition output yet"):
            client.feedback(Feedback(run_id=run_id, stage="decomposition", text="more steps"))
        stored = client.feedback(Feedback(run_id=run_id, stage="observation", retry=True))
        assert stored.id and stored.created_at
        wait_for(lambda: [f.id for f in got] == [stored.id], 10, "feedback announcement")
        assert client.pending("observation", run_id=run_id)[0].feedback.id == stored.id


def test_skill_submission_skips_the_language_stages(deployment, store):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        run_id = client.submit(samples.request())
        for stage, content in samples.chain("lifted_skill"):
            samples.committed(client, run_id, stage, content)
        client.save_skill(SkillSave(run_id=run_id, name="ball-basket"))
        assert [s.name for s in client.skills()] == ["ball-basket"]

        reused = client.submit(
            TaskRequest(instruction="again", scene="ball_basket", seed=9, skill="ball-basket")
        )
        headers = {h.stage: h for h in client.run(reused).artifacts}
        assert headers["lifted_skill"].provenance.provider == "skill"
        samples.committed(client, reused, "observation", samples.observation_sample())
        assert client.pending("decomposition", run_id=reused) == []
        assert client.pending("parameters", run_id=reused) == []  # the scene is not measured
        samples.committed(client, reused, "scene_facts", samples.scene_facts_sample())
        assert client.pending("parameters", run_id=reused)[0].inputs == {
            "lifted_skill": 1,
            "observation": 1,
            "scene_facts": 1,
        }
        with pytest.raises(RemoteError, match="unknown skill 'nope'; valid: ball-basket"):
            client.submit(TaskRequest(instruction="x", scene="ball_basket", skill="nope"))


def _raw_get(session, key, payload, encoding):
    replies = list(session.get(key, payload=payload, encoding=zenoh.Encoding(encoding), timeout=10))
    assert len(replies) == 1, f"no reply from {key}"
    reply = replies[0]
    assert reply.err is not None, f"{key} accepted a bad payload"
    return codec.decode(reply.err.payload.to_bytes(), str(reply.err.encoding))


STORE_QUERYABLES = {
    "task/submit": "TaskRequest",
    "store/commit": "ArtifactCommit",
    "store/error": "ErrorRecord",
    "store/read": "ArtifactQuery",
    "store/run": "RunQuery",
    "store/runs": "RunListQuery",
    "store/pending": "PendingQuery",
    "store/skills/save": "SkillSave",
    "store/skills/get": "SkillQuery",
    "store/skills/list": "Empty",
    "run/r1/feedback": "Feedback",
    "svc/store/health": "Empty",
}


def test_bad_input_to_every_queryable_gets_an_error_reply(deployment):
    deployment.extra_env["GTA2_BUS__MAX_PAYLOAD_BYTES"] = str(1 << 20)
    deployment.start("store")
    with deployment.bus() as bus:
        play_robot(bus)
        wait_alive(bus, "store")
        session = bus.session
        wrong, wrong_encoding = codec.encode(samples.robot_state())
        oversize, oversize_encoding = codec.encode(
            TaskRequest(instruction="x" * 2000, scene="s", tags={"blob": "y" * (2 << 20)})
        )
        for suffix, schema_name in STORE_QUERYABLES.items():
            key = f"{deployment.prefix}/{suffix}"
            claimed = f"application/msgpack;gta2.{schema_name}/1"
            garbage = _raw_get(session, key, b"\xc1\x00\xff", claimed)
            assert garbage.code == "schema" and "not valid msgpack" in garbage.message
            schema = _raw_get(session, key, wrong, wrong_encoding)
            assert schema.code == "schema" and "got RobotState" in schema.message, key
            version = _raw_get(session, key, b"\x80", f"application/msgpack;gta2.{schema_name}/99")
            assert "version 99 is not supported" in version.message
            big = _raw_get(session, key, oversize, oversize_encoding)
            assert big.code == "payload_too_large" and "exceeds the limit" in big.message
        # still serving valid requests afterwards
        client = StoreClient(bus)
        run_id = client.submit(samples.request())
        assert client.run(run_id).run.request == samples.request()
        assert bus.request(bus.keys.health("store"), Empty(), Health).service == "store"


class CommitLoad:
    """Commits ``total`` versions of one run's decomposition on a thread of its own, keeping
    each acknowledged version; :meth:`check` finds every one of them in the store."""

    def __init__(self, client: StoreClient, run_id: str, total: int) -> None:
        self.client, self.run_id, self.total = client, run_id, total
        self.acked: dict[int, int] = {}
        self.errors: list[BaseException] = []
        self.thread = threading.Thread(target=self._commit)
        self.thread.start()

    def _commit(self) -> None:
        try:
            for i in range(self.total):
                content = Decomposition(
                    subtasks=[Subtask(name=f"s{i}", description="d")], rationale=f"commit {i}"
                )
                reply = samples.committed(
                    self.client, self.run_id, "decomposition", content, feedback_id=f"load-{i}"
                )
                self.acked[i] = reply.header.version
        except BaseException as exc:  # surfaced by check()
            self.errors.append(exc)

    def wait_acked(self, count: int) -> None:
        wait_for(lambda: len(self.acked) >= count, 60, f"{count} acknowledged commits")

    def check(self) -> None:
        self.thread.join(timeout=180)
        assert not self.errors and len(self.acked) == self.total
        versions = [h.version for h in self.client.headers(self.run_id, "decomposition")]
        assert sorted(self.acked.values()) == versions == list(range(1, self.total + 1))
        for i in range(0, self.total, 37):
            artifact = self.client.read(self.run_id, "decomposition", self.acked[i])
            assert artifact.content.rationale == f"commit {i}"


def _loaded_run(client: StoreClient) -> str:
    run_id = client.submit(samples.request())
    samples.committed(client, run_id, "observation", samples.observation_sample())
    return run_id


def test_acknowledged_commits_survive_kill_9(deployment, store):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus, patience_s=60)
        load = CommitLoad(client, _loaded_run(client), total=1000)
        load.wait_acked(300)
        store.kill(signal.SIGKILL)
        restarted = deployment.start("store")
        load.check()
        restarted.stop()
    check = sqlite3.connect(deployment.data_dir / "store.sqlite3")
    assert check.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_two_instances_on_postgres_serve_at_once_and_one_killed_loses_nothing(deployment, postgres):
    """Both instances answer; kill -9 of the one that answers mid-load: the other serves on,
    and every acknowledged commit is there."""
    deployment.extra_env |= {
        "GTA2_STORE__BACKEND": "postgres",
        "GTA2_STORE__POSTGRES_DSN": postgres.database(),
    }
    instances = {
        name: deployment.start("store", "--instance", name, name=name)
        for name in ("store-a", "store-b")
    }
    with deployment.bus() as bus:
        play_robot(bus)
        wait_alive(bus, "store", count=2)
        healths = bus.request_all(bus.keys.health("store"), Empty(), Health)
        assert sorted((h.instance, h.detail["backend"]) for h in healths) == [
            ("store-a", "postgres"),
            ("store-b", "postgres"),
        ]
        client = StoreClient(bus, patience_s=60)
        run_id = _loaded_run(client)
        load = CommitLoad(client, run_id, total=600)
        load.wait_acked(200)
        [answering] = [n for n, p in instances.items() if f"run {run_id} submitted" in p.log()]
        instances[answering].kill(signal.SIGKILL)
        load.check()
        [survivor] = set(instances) - {answering}
        assert [h.instance for h in bus.request_all(bus.keys.health("store"), Empty(), Health)] == [
            survivor
        ]
