"""gta2 service processes; each sub-package is one service and talks to the others over Zenoh."""
