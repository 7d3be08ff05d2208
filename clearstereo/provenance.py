"""Where a measured number came from: the code (version, git commit, a dirty tree), the libraries, the machine and
a content hash of each data set read. Every result file (study.json and study.md, evaluate's results, the
benches' JSON) records it, so a stale table can be told from a fresh one.

A data set's hash is its files' bytes in path order, a sample's meta.json without its timings (the one field that
changes from one rendering of the same sample to the next), so the same data rendered twice hashes the same; a
clearstereo dataset's config hashes (`config_sha256` in its samples' meta.json) are given beside it.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

LIBRARIES = ("torch", "numpy", "mitsuba", "drjit", "bpy", "embreex", "openexr", "pyoidn")
SKIPPED = {"manifest.json"}  # a dataset's manifest: its counts and locks change with every run, not its samples
VOLATILE = ("timings",)  # a meta.json's fields that differ between two renderings of the same sample
RACY_S = 3.0  # a file modified this recently is hashed again next time (see data_hash)


def code_state() -> dict:
    """The clearstereo version and, for a source checkout, its git commit and whether tracked files differ from it."""
    import clearstereo

    out = {"clearstereo": clearstereo.__version__, "commit": None, "dirty": None}
    root = Path(clearstereo.__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return out  # an installed wheel: the version is all there is
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=30)
        changed = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, timeout=30
        )
    except (OSError, subprocess.TimeoutExpired):
        return out
    if head.returncode == 0:
        out["commit"] = head.stdout.strip()
        out["dirty"] = bool(changed.stdout.strip()) if changed.returncode == 0 else None
    return out


def library_versions(names: tuple[str, ...] = LIBRARIES) -> dict:
    """{"python": version, name: version or None} of the installed distributions named."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def usable_cpus() -> int:
    """The cores this process may run on (its affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def machine() -> dict:
    """CPU, cores this process may use, the thread settings in force and, where torch is loaded, its GPU."""
    usable = usable_cpus()
    out = {
        "system": f"{platform.system()} {platform.release()}",
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "usable_cpus": usable,
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "memory_gib": _memory_gib(),
    }
    torch = sys.modules.get("torch")  # never imported for this: a renderer bench has no torch to ask
    if torch is not None:
        out["torch_threads"] = torch.get_num_threads()
        out["gpu"] = torch.cuda.get_device_name(0) if torch.cuda.is_available() else None
    return out


def _memory_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except (OSError, ValueError, IndexError):
        pass
    return None


def data_hash(folder: str | Path) -> dict:
    """{"sha256", "files", "bytes", "config_sha256"} of every file under `folder` (dot-files and a dataset's
    manifest left out), meta.json files without their timings.

    Each file's digest is kept in a cache (`cache_dir()`), keyed by its path, size and modification time as git's
    index keys them, so a study report or an evaluation that records a large dataset reads its bytes once, not on
    every run; a file changed since is read again. A file modified in the last seconds is not cached (a rewrite of
    the same size within the file system's time step would look unchanged)."""
    root = Path(folder).resolve()
    cache_file = cache_dir() / f"{hashlib.sha256(str(root).encode()).hexdigest()[:24]}.json"
    try:
        cached = json.loads(cache_file.read_text())
    except (OSError, ValueError):
        cached = {}
    fresh, now = {}, time.time()
    digest, files, size, configs = hashlib.sha256(), 0, 0, set()
    paths = sorted(p for p in root.rglob("*") if p.is_file() and not _skipped(p.relative_to(root)))
    for p in paths:
        rel, st = p.relative_to(root).as_posix(), p.stat()
        key = [st.st_size, st.st_mtime_ns]
        hit = cached.get(rel)
        if hit is not None and hit[:2] == key:
            file_sha, file_size, config = hit[2], hit[3], hit[4]
        else:
            file_sha, file_size, config = _file_digest(p)
        if now - st.st_mtime > RACY_S:
            fresh[rel] = [*key, file_sha, file_size, config]
        if config is not None:
            configs.add(config)
        digest.update(f"{rel}\0{file_sha}\n".encode())
        files += 1
        size += file_size
    if fresh != cached:
        _write_cache(cache_file, fresh)
    return {"sha256": digest.hexdigest(), "files": files, "bytes": size, "config_sha256": sorted(configs)}


def cache_dir() -> Path:
    """Where data_hash keeps its files' digests: $XDG_CACHE_HOME/clearstereo/data-hashes (~/.cache by default),
    outside the data, which may be read-only."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "clearstereo" / "data-hashes"


def _file_digest(p: Path) -> tuple[str, int, str | None]:
    """(sha256, bytes hashed, the config hash a meta.json records or None) of one file."""
    h = hashlib.sha256()
    if p.name == "meta.json":
        meta, config = json.loads(p.read_text()), None
        if isinstance(meta, dict):
            config = meta.get("config_sha256")
            meta = {k: v for k, v in meta.items() if k not in VOLATILE}
        body = json.dumps(meta, sort_keys=True).encode()
        h.update(body)
        return h.hexdigest(), len(body), config
    with open(p, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest(), p.stat().st_size, None


def _write_cache(path: Path, entries: dict) -> None:
    """Temp name and rename, so two processes hashing the same data never leave half a file; a cache that
    cannot be written (a read-only home) costs only the time to hash again."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(entries))
        os.replace(tmp, path)
    except OSError:
        pass


def _skipped(rel: Path) -> bool:
    return any(part.startswith(".") for part in rel.parts) or rel.as_posix() in SKIPPED


def provenance(data: dict[str, str | Path] | None = None, hashes: dict | None = None, code: dict | None = None) -> dict:
    """The record a result file keeps: {"code", "libraries", "machine", "data": {name: data_hash}}. `hashes`: a
    dict kept by the caller, {folder: data_hash}, so a process that records the same data often hashes it once.
    `code`: a `code_state()` taken when the work began (default: now)."""
    hashes = {} if hashes is None else hashes
    out = {}
    for name, path in (data or {}).items():
        key = str(Path(path).resolve())
        if key not in hashes:
            hashes[key] = data_hash(path)
        out[name] = {"path": str(path), **hashes[key]}
    return {"code": code or code_state(), "libraries": library_versions(), "machine": machine(), "data": out}


def markdown(prov: dict) -> list[str]:
    """A few lines for the top of a report: code, libraries, machine, data."""
    code, libs, m = prov["code"], prov["libraries"], prov["machine"]
    commit = "no git checkout" if code["commit"] is None else code["commit"][:12] + (" (dirty tree)" if code["dirty"] else "")
    lines = [
        f"- code: clearstereo {code['clearstereo']}, commit {commit}",
        "- libraries: " + ", ".join(f"{k} {v}" for k, v in libs.items() if v is not None),
        f"- machine: {m['cpu']}, {m['usable_cpus']} of {m['cpu_count']} CPUs"
        + (f", torch threads {m['torch_threads']}" if "torch_threads" in m else "")
        + (f", GPU {m['gpu']}" if m.get("gpu") else ", no GPU")
        + (f", {m['memory_gib']} GiB" if m.get("memory_gib") else ""),
    ]
    for name, d in prov["data"].items():
        configs = f", config {', '.join(d['config_sha256'])}" if d["config_sha256"] else ""
        lines.append(f"- data {name}: {d['files']} files, sha256 {d['sha256'][:16]}{configs}")
    return lines
