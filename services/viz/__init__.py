"""The visualization service: one rerun recording per run, rebuilt from the store."""
