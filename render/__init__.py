"""Exact ground truth, image backends (Mitsuba, Blender), sample writers and the dataset layout."""
