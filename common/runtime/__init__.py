"""What every service process stands on: the bus session, the service base, the stage
worker, the store and robot clients, the settings, and the service manifests."""
