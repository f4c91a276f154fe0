"""The compiler: grounded skill → validated, fully numeric program (never code)."""
