"""One-off measurements behind the zoo READMEs (each module docstring: what it measures and its command)."""
