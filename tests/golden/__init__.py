"""Golden export files (regenerate with ``python tests/golden/regen.py``)."""
