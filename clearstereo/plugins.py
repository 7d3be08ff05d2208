"""What a user's own package adds, found by its entry points (Python's convention: pytest finds its plugins so).

A package declares them in its pyproject.toml; nothing in clearstereo is edited:

  [project.entry-points."clearstereo.families"]
  my_kitchen = "my_kitchen.families"           # a module whose @family / @one_part decorators register families
  [project.entry-points."clearstereo.materials"]
  my_kitchen = "my_kitchen:MATERIALS"          # a template file (a path) or a mapping of templates by name
  [project.entry-points."clearstereo.readers"]
  flatpairs = "my_kitchen.reader:FlatPairs"    # a StereoDataset subclass, read as --data flatpairs=DIR

Each group is read once per process, when its registry is first read (so spawned workers, `stats`, `check
--repair` and a grow see what the command saw), in the order of (package, entry point) for the same registry
in every process. A plugin that does not import, or that names something already registered, is one line naming
the plugin and its package (a PluginError, exit 2). What a plugin made is recorded: a sample's meta.json names
the packages (and versions) whose families or templates it drew, the manifest every plugin installed.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import metadata

from clearstereo.errors import UserError

GROUPS = ("clearstereo.families", "clearstereo.materials", "clearstereo.readers")


class PluginError(UserError):
    pass


@dataclass(frozen=True)
class Plugin:
    group: str
    name: str  # the entry point's name
    value: str  # "module" or "module:attribute"
    package: str  # the distribution that declares it
    version: str

    @property
    def module(self) -> str:
        return self.value.partition(":")[0].strip()

    def where(self) -> str:
        return f"plugin {self.name!r} ({self.group} = {self.value!r}) of package {self.package} {self.version}"

    def load(self):
        """The object the entry point names (a module, for a bare module name); any failure is one line."""
        try:
            return metadata.EntryPoint(self.name, self.value, self.group).load()
        except UserError as e:
            raise PluginError(f"{self.where()}: {e}") from None
        except Exception as e:  # the user's code: whatever it raises is theirs to fix, said in one line
            raise PluginError(f"{self.where()}: failed to load: {type(e).__name__}: {e}") from None

    def record(self) -> dict:
        return {"package": self.package, "version": self.version}


@functools.cache
def plugins(group: str) -> tuple[Plugin, ...]:
    """The entry points of `group` that installed packages declare, by (package, name)."""
    if group not in GROUPS:
        raise ValueError(f"plugin group: expected one of {', '.join(GROUPS)}, got {group!r}")
    found = {}
    for ep in metadata.entry_points(group=group):
        dist = getattr(ep, "dist", None)
        package = dist.metadata["Name"] if dist is not None else "?"
        version = dist.version if dist is not None else "?"
        found.setdefault((package, ep.name), Plugin(group, ep.name, ep.value, package, version))  # a path seen twice
    return tuple(found[k] for k in sorted(found))


def of_module(module: str) -> Plugin | None:
    """The families plugin whose module (or a module under it) `module` is; None for clearstereo's own."""
    for p in plugins("clearstereo.families"):
        if module == p.module or module.startswith(p.module + "."):
            return p
    return None


def installed() -> dict[str, dict]:
    """Every plugin installed, by group: {group: {name: {package, version}}} (groups without any left out)."""
    return {g: {p.name: p.record() for p in plugins(g)} for g in GROUPS if plugins(g)}


def absent(recorded: dict) -> str:
    """A hint naming the packages a manifest's `plugins` record holds that are not installed here ('' if none)."""
    here = {(p.package, p.name) for g in GROUPS for p in plugins(g)}
    gone = sorted({f"{r['package']} {r['version']}" for g in recorded.values() for n, r in g.items() if (r["package"], n) not in here})
    return f" (the dataset was made with plugins not installed here: {', '.join(gone)}; install them)" if gone else ""


def packages(used: list[Plugin]) -> dict[str, str]:
    """{package: version} of the plugins in `used` (what a sample's meta.json records)."""
    return {p.package: p.version for p in sorted(used, key=lambda p: p.package)}
