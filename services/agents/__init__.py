"""The language-agent roles: prompts, request building, provider selection."""
