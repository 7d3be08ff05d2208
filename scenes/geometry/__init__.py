"""Geometry: the triangle mesh and its primitives (`mesh`), extrusions and sweeps (`outline`), a shape
description as its triangles (`shapes`), texture sizes fitted to the view (`texel`), first hits and
occlusion on triangles (`embree`)."""
