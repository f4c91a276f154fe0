"""The README's minimal client is the one the end-to-end tests run, verbatim."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_shows_the_tested_minimal_client():
    client = (ROOT / "tests" / "e2e" / "minimal_client.py").read_text()
    body = client[client.index("import queue") :]
    assert body in (ROOT / "README.md").read_text()
