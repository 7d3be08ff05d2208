"""Renderer-independent scene description and seeded procedural samplers (no renderer imports here)."""
