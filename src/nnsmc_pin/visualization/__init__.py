"""Visualization layer: meshcat scenes and self-contained HTML animations (the ``viz`` extra)."""
