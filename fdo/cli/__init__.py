"""Command-line interface (``fdo ...``)."""
