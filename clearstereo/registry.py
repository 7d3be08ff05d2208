"""Registries that name what they hold as "module:function", imported when first used: a lower layer lists what
the layers above it provide (a family's sampler, a layout, a shape read from a file, a backend) without an
import that would point up."""

from __future__ import annotations

import importlib


def resolve(ref):
    """The object `ref` ("package.module:name") names; anything else is itself (a registry may hold a name or
    the object)."""
    if not isinstance(ref, str):
        return ref
    module, name = ref.split(":")
    return getattr(importlib.import_module(module), name)
