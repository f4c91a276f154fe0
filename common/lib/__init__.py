"""Libraries two or more services share: task-axis control, perception, providers,
geometry and structured edits. They know nothing of Zenoh or of any service."""
