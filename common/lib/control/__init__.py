"""Task-axis control shared by the compiler (validation) and the executor (run time).

* :mod:`.controllers` — the controller vocabulary of Table II, one module per type: schema,
  run-time controller, listing line, compile-time facts, prompt row; :mod:`.library` builds
  a grounded controller's implementation
* :mod:`.features` — the feature vocabulary of Table I, one module per kind: schema, textual
  form, run-time and compile-time value rules, prompt row; feature values at run time and
  attachment to the TCP (:mod:`.features.state`)
* :mod:`.kinds` — how both vocabularies collect their kinds (one module each)
* :mod:`.objective` — the typed result every controller returns each tick
* :mod:`.frames` — the task-frame rule (axis → frame) the controllers share
* :mod:`.profile` — waypoint timing; :mod:`.dmp` and :mod:`.demos` — movement primitives
* :mod:`.composition` — strict-priority null-space composition into one TCP command
* :mod:`.step` — one program step: gripper timing, attachment, termination
* :mod:`.notation` — number formats of the program listing

Everything is in the robot base frame, SI units; nothing here talks to a robot or a bus.

Layers: ``common.contracts.controllers``/``features`` re-export the two vocabularies (the
wire contracts import them from here); the vocabularies import only ``common.contracts.base``
and ``errors`` at run time, so there is no import cycle.
"""
