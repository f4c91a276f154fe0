"""Task-axis control shared by the compiler (validation) and the executor (run time).

* :mod:`.features` — feature values at run time (Table I), attachment to the TCP
* :mod:`.objective` — the typed result every controller returns each tick
* :mod:`.position`, :mod:`.orientation`, :mod:`.force`, :mod:`.gripper`, :mod:`.shapes` —
  the eight controllers of Table II; :mod:`.library` maps schema → implementation
* :mod:`.profile` — waypoint timing; :mod:`.dmp` and :mod:`.demos` — movement primitives
* :mod:`.composition` — strict-priority null-space composition into one TCP command
* :mod:`.step` — one program step: gripper timing, attachment, termination

Everything is in the robot base frame, SI units; nothing here talks to a robot or a bus.
"""
