"""pydantic models for every gta2 contract, one module per concept.

* :mod:`.features` — Table I feature definitions and their textual forms
* :mod:`.controllers` — Table II controllers (lifted or grounded)
* :mod:`.skill` — decomposition, lifted skill, parameters
* :mod:`.observation` — the RGB-D view; :mod:`.grounding` — the Vision Module's output
* :mod:`.program` — the compiled program; :mod:`.outcome` — execution and evaluation
* :mod:`.robot` — the robot interface; :mod:`.artifact` — the envelope with lineage
* :mod:`.messages` — service requests, replies and streams; :mod:`.registry` — bus schemas
"""
