"""Clients of a deployment: the ``gta2`` command line, the benchmark, the viewer launcher.

They talk to the services over the bus and import no service.
"""
