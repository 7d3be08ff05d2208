"""Stereo networks and checkpoint loading."""
