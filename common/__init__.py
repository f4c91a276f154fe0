"""Contracts shared by every gta2 service: schemas, key expressions, bus, settings, providers.

Nothing in this package imports a service.
"""

__version__ = "0.1.0"
