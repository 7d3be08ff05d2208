"""The `clearstereo` console script."""
