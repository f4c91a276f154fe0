"""The README's minimal Zenoh client, verbatim: submit a task and wait for its evaluation
using nothing but zenoh and msgpack (not the project's helpers).

    python tests/e2e/minimal_client.py [ROUTER] [PREFIX] [SCENE] [SEED] [INSTRUCTION]
"""

import queue
import sys

import msgpack
import zenoh

ROUTER, PREFIX = "tcp/127.0.0.1:7447", "gta2"
SCENE, SEED, INSTRUCTION = "ball_basket", 3, "Put the ball into the basket"
if len(sys.argv) > 1:
    ROUTER, PREFIX, SCENE, SEED, INSTRUCTION = sys.argv[1:6]

conf = zenoh.Config()
conf.insert_json5("mode", '"peer"')
conf.insert_json5("connect/endpoints", f'["{ROUTER}"]')
conf.insert_json5("scouting/multicast/enabled", "false")

request = {
    "kind": "request",
    "instruction": INSTRUCTION,
    "scene": SCENE,
    "seed": int(SEED),
    "robot_id": "sim0",
    "skill": None,
    "tags": {},
}
encoding = zenoh.Encoding("application/msgpack;gta2.TaskRequest/1")

with zenoh.open(conf) as session:
    replies = []
    for _attempt in range(50):  # the store may not be discovered on the very first query
        replies = list(
            session.get(
                f"{PREFIX}/task/submit",
                payload=msgpack.packb(request),
                encoding=encoding,
                timeout=2.0,
            )
        )
        if replies:
            break
    run_id = msgpack.unpackb(replies[0].ok.payload.to_bytes())["run_id"]

    evaluations = queue.Queue()
    session.declare_subscriber(
        f"{PREFIX}/run/{run_id}/evaluation",
        lambda sample: evaluations.put(msgpack.unpackb(sample.payload.to_bytes(), timestamp=3)),
    )
    announcement = evaluations.get(timeout=900)
    evaluation = announcement["artifact"]["content"]
    print(run_id, "SUCCESS" if evaluation["success"] else "FAILURE", evaluation["predicate"])
