"""Renderer-independent exact ground truth: pixel-centre rays cast against the very triangles a renderer
receives (`raycast`), and the stereo labels made from them (`compute`)."""

from clearstereo.groundtruth.compute import GroundTruth, compute_ground_truth

__all__ = ["GroundTruth", "compute_ground_truth"]
