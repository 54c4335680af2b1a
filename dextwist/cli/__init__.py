"""Command-line interface (``dextwist ...``)."""
