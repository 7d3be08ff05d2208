"""Datasets, augmentation, loss, trainer and evaluation (reads datasets from disk)."""
