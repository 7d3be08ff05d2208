"""Layout and packaging: one installed namespace, imports that follow the data flow, heavy libraries loaded
only by the subcommand that needs them."""

import ast
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from conftest import ROOT, train_cli

SUBPACKAGES = ("scenes", "materials", "groundtruth", "render", "dataset", "training", "model", "study")
# clearstereo.<key> must not import clearstereo.<value>. The layers, bottom up: scenes -> materials -> groundtruth
# (labels from geometry) and render (the renderer: backends, camera) -> dataset (the pipeline that writes the
# files: config, shards, manifest, workers, sample writer, check, preview, stats) -> files on disk -> training,
# which drives the model (model imports nothing of training); a study drives them all from above, and nothing
# imports it. Names in strings count as imports (named_modules).
FORBIDDEN = {
    "scenes": {"groundtruth", "render", "dataset", "model", "training", "study"},
    "materials": {"groundtruth", "render", "dataset", "model", "training", "study"},
    "groundtruth": {"render", "dataset", "model", "training", "study"},
    "render": {"groundtruth", "dataset", "training", "model", "study"},
    "dataset": {"training", "model", "study"},
    "model": {"training", "render", "dataset", "scenes", "materials", "groundtruth", "study"},
    "training": {"render", "dataset", "groundtruth", "study"},
    "study": set(),
}
SOURCE_DIRS = ("clearstereo", *SUBPACKAGES)
OWN_TOP_LEVEL = {*SUBPACKAGES, "cli", "confschema"}  # the names of 0.1's top-level packages


def imports(path):
    """(module, is_relative) of every import in a file."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, False
        elif isinstance(node, ast.ImportFrom):
            yield node.module or "", node.level > 0


def python_files(*dirs):
    for d in dirs:
        yield from (p for p in (ROOT / d).rglob("*.py") if "reference" not in p.parts)


def tree_modules() -> set[str]:
    return {_module_name(p) for p in python_files(*SOURCE_DIRS)}


def named_modules(source: str, modules: set[str]) -> set[str]:
    """The clearstereo modules a file imports or names in a string (a registry's "module:function", an
    importlib target): what it depends on, at import or at run time. Logger names and plugin groups are names,
    not modules."""
    from clearstereo.plugins import GROUPS

    tree = ast.parse(source)
    logger = {
        id(a)
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and getattr(n.func, "attr", getattr(n.func, "id", "")) == "getLogger"
        for a in n.args
    }
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("clearstereo"):
            out |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("clearstereo")}
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in logger and node.value not in GROUPS:
            module = node.value.partition(":")[0]
            if module in modules:
                out.add(module)
    return out


def direction_violations(package: str, sources: dict, modules: set[str]) -> list[str]:
    out = []
    for path, text in sources.items():
        used = {m.split(".")[1] for m in named_modules(text, modules) if m.count(".") >= 1}
        out += [f"{path} names clearstereo.{p}" for p in sorted(used & FORBIDDEN[package])]
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_import_directions(package):
    """Imports and module names in strings alike (a registry naming a module above is an import in disguise)."""
    sources = {p.relative_to(ROOT): p.read_text() for p in python_files(package)}
    assert not direction_violations(package, sources, tree_modules())


def test_no_module_takes_another_modules_private_names():
    """What two modules share is public in the one that defines it (scenes.samplers.placement, not layouts._place_objects):
    an import of another module's _name is a hidden dependency."""
    for path in python_files(*SOURCE_DIRS):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("clearstereo"):
                private = [a.name for a in node.names if a.name.startswith("_") and not a.name.startswith("__")]
                assert not private, f"{path.relative_to(ROOT)} imports {private} from {node.module}"


def test_no_module_reaches_into_another_modules_objects():
    """A handler or a helper asks the object it is given through public names (mitsuba_bsdfs.Inputs, the Blender
    backend's `image`): `obj._name` where `_name` is a private attribute or method of another module's class
    is a hidden dependency, as a private import is. Third-party privates (argparse's) are not ours to judge."""
    modules = {p: ast.parse(p.read_text()) for p in python_files(*SOURCE_DIRS)}
    defined: dict[str, set] = {}
    for path, tree in modules.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                for item in node.body:
                    if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and item.name.startswith("_"):
                        defined.setdefault(item.name, set()).add(path)
            if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store) and isinstance(node.value, ast.Name):
                if node.value.id == "self" and node.attr.startswith("_"):
                    defined.setdefault(node.attr, set()).add(path)
    for path, tree in modules.items():
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")):
                continue
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
                continue
            owners = defined.get(node.attr, set())
            assert not owners or path in owners, (
                f"{path.relative_to(ROOT)}:{node.lineno} takes .{node.attr}, private to {sorted(str(o.relative_to(ROOT)) for o in owners)}"
            )


def _module_name(path) -> str:
    """clearstereo.<...> of a source file (the root folders are the namespace's subpackages)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    parts = parts[:-1] if parts[-1] == "__init__" else parts
    return ".".join(parts if parts[0] == "clearstereo" else ["clearstereo", *parts])


def test_no_import_cycles_not_even_inside_functions():
    """Modules import one way, with no loop through an import tucked inside a function (which only hides it:
    scenes.description.scene -> shapes -> assets -> scene was one). A module that needs one of its users' names takes them
    from a registry its users fill (scenes.geometry.shapes.BUILDERS, render.backends.BACKENDS); a module named in a
    string counts as imported."""
    files = {_module_name(p): p for p in python_files(*SOURCE_DIRS)}
    graph = {name: sorted(named_modules(path.read_text(), set(files)) & files.keys() - {name}) for name, path in files.items()}

    state = {}  # 1: on the current path, 2: done

    def visit(m, path):
        state[m] = 1
        for n in graph[m]:
            assert state.get(n) != 1, "import cycle: " + " -> ".join([*path[path.index(n) :], n])
            if n not in state:
                visit(n, [*path, n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


# scenes/ in four layers, bottom up: what a shape is, what a scene is, what draws one, the user's own worlds.
SCENE_LAYERS = ("geometry", "description", "samplers", "worlds")


def scene_layer_violations(sources: dict, modules: set[str]) -> list[str]:
    out = []
    for path, text in sources.items():
        rank = SCENE_LAYERS.index(Path(path).parts[1])
        for module in sorted(named_modules(text, modules)):
            parts = module.split(".")
            if parts[:2] == ["clearstereo", "scenes"] and len(parts) > 2 and parts[2] in SCENE_LAYERS[rank + 1 :]:
                out.append(f"{path} ({SCENE_LAYERS[rank]}) names {module}, a layer above")
    return out


def test_scene_layers_import_only_those_below():
    """A module of scenes/<layer>/ imports nothing from a layer above its own, not even inside a function, and
    names none in a string: what a lower layer holds of the layers above (families, layouts, the shapes read
    from a world file, a world's checks) those register themselves, and the scenes package imports them."""
    assert sorted(p.name for p in (ROOT / "scenes").iterdir() if p.is_dir() and p.name != "__pycache__") == sorted(SCENE_LAYERS)
    assert [p.name for p in (ROOT / "scenes").glob("*.py")] == ["__init__.py"]  # every module in its layer, the catalog above them
    sources = {p.relative_to(ROOT): p.read_text() for layer in SCENE_LAYERS for p in python_files(f"scenes/{layer}")}
    assert not scene_layer_violations(sources, tree_modules())


@pytest.mark.parametrize(
    "where, planted",
    [
        ("scenes/geometry/shapes.py", 'BUILDERS["gltf"] = "clearstereo.scenes.worlds.assets:load_gltf_part"\n'),
        ("scenes/description/families.py", 'importlib.import_module("clearstereo.scenes.samplers.objects")\n'),
        ("render/camera.py", 'TABLE = {"room": "clearstereo.dataset.generate:generate"}\n'),
    ],
)
def test_a_planted_upward_string_reference_fails_the_layer_tests(where, planted):
    """What the layer tests would say of main with one upward reference written as a string."""
    modules = tree_modules()
    package = where.split("/")[0]
    sources = {Path(where): (ROOT / where).read_text() + planted}
    found = scene_layer_violations(sources, modules) if package == "scenes" else direction_violations(package, sources, modules)
    assert found and where in found[0], found
    assert not (scene_layer_violations if package == "scenes" else lambda s, m: direction_violations(package, s, m))(
        {Path(where): (ROOT / where).read_text()}, modules
    )


def test_shared_core_imports_no_subpackage():
    """clearstereo/*.py (schema, fileio, sample_format, colour, errors) serve everyone; only the dispatcher
    reaches into the subpackages (lazily)."""
    for path in (ROOT / "clearstereo").glob("*.py"):
        if path.name in ("cli.py", "__main__.py"):
            continue
        used = {m.split(".")[1] for m in named_modules(path.read_text(), tree_modules()) if m.count(".") >= 1}
        assert not used & set(SUBPACKAGES), f"{path.name} names {sorted(used & set(SUBPACKAGES))}"


def test_everything_imports_through_the_namespace():
    """No bare `import render` or relative imports anywhere (source, tests, benches), and no sys.path patches."""
    for path in python_files(*SOURCE_DIRS, "tests", "bench"):
        for module, relative in imports(path):
            assert not relative, f"{path.relative_to(ROOT)}: relative import of {module!r}"
            assert module.split(".")[0] not in OWN_TOP_LEVEL, f"{path.relative_to(ROOT)}: imports {module!r}, not clearstereo.{module}"
        if path.parent.name != "tests":
            assert "sys.path" not in path.read_text(), f"{path.relative_to(ROOT)} patches sys.path"


def test_tests_are_grouped_by_contribution_and_share_only_helper_modules():
    """Tests live in a folder per kind of contribution (tests/README.md names them; only the architecture and
    registry tests, which hold everyone, at the top), and share code through the helper modules at the top,
    never by importing another test module (which would work or not by collection order)."""
    tests = ROOT / "tests"
    assert sorted(p.name for p in tests.glob("test_*.py")) == ["test_architecture.py", "test_registry.py"]
    groups = sorted({p.parent.name for p in tests.glob("*/test_*.py")})
    readme = (tests / "README.md").read_text()
    assert all(f"`{g}/`" in readme for g in groups), groups
    for path in python_files("tests"):
        for module, _ in imports(path):
            assert not module.startswith("test_"), f"{path.relative_to(ROOT)} imports the test module {module}"


def test_installed_names_and_entry_points_work_beside_a_users_own_packages(tmp_path):
    """From a folder holding a user's model.py, training/, render/ and dataset/, the CLI still finds its own modules."""
    (tmp_path / "model.py").write_text("raise SystemExit('the user model.py was imported')\n")
    for name in ("training", "render", "dataset"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text(f"raise SystemExit('the user {name}/ was imported')\n")
    code = (
        "import importlib.util, sys; import clearstereo, clearstereo.cli, clearstereo.model.checkpoint, "
        "clearstereo.training.trainer, clearstereo.dataset.generate; "
        "print([n for n in ('scenes', 'materials', 'groundtruth', 'cli', 'confschema') if importlib.util.find_spec(n)])"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "[]", res.stdout + res.stderr
    for cmd in (["-m", "clearstereo", "--version"], ["-m", "clearstereo", "train", "--help"], ["-m", "clearstereo", "predict", "--help"]):
        res = subprocess.run([sys.executable, *cmd], cwd=tmp_path, capture_output=True, text=True)
        assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.count("(default:") >= 3  # --help shows defaults
    script = ROOT / ".venv" / "bin" / "clearstereo"
    exe = script if script.exists() else "clearstereo"
    res = subprocess.run([str(exe), "--version"], cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.startswith("clearstereo "), res.stdout + res.stderr


def test_the_wheel_installs_only_the_clearstereo_namespace(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    (wheel,) = tmp_path.glob("clearstereo-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))}
    assert top == {"clearstereo"}, top
    for sub in SUBPACKAGES:
        assert f"clearstereo/{sub}/__init__.py" in names
    assert "clearstereo/materials/builtin.yaml" in names and "clearstereo/render/backends/mitsuba.py" in names
    assert not any(n.startswith("clearstereo/tests") or "/reference/" in n for n in names)


def test_no_heavy_imports_at_cli_start(tiny_dataset, tmp_path):
    code = (
        "import sys; from clearstereo.cli import main; rc = main(['preview', sys.argv[1], '--out', sys.argv[2]]);"
        "heavy = [m for m in ('torch', 'mitsuba', 'bpy', 'numba') if m in sys.modules]; print(heavy); sys.exit(rc or bool(heavy))"
    )
    res = subprocess.run([sys.executable, "-c", code, str(tiny_dataset), str(tmp_path / "p.png")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    code = "import sys; from clearstereo.cli import build_parser; build_parser(); print([m for m in ('torch', 'mitsuba', 'bpy', 'numba') if m in sys.modules])"
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr


def test_predict_and_train_run_from_a_folder_with_the_users_own_packages(tmp_path, tiny_dataset):
    import numpy as np
    import torch
    from PIL import Image

    from clearstereo.model.checkpoint import save_model
    from clearstereo.model.config import ModelConfig
    from clearstereo.model.stereo import StereoModel

    (tmp_path / "model.py").write_text("raise SystemExit('the user model.py was imported')\n")
    for name in ("training", "render", "dataset"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text(f"raise SystemExit('the user {name}/ was imported')\n")
    torch.manual_seed(0)
    save_model(StereoModel(ModelConfig(mono_encoder=None, hidden_dims=(32, 32, 32))), tmp_path / "m.pth")
    rng = np.random.default_rng(0)
    for name in ("l.png", "r.png"):
        Image.fromarray(rng.integers(0, 255, (32, 64, 3), dtype=np.uint8)).save(tmp_path / name)
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "clearstereo",
            "predict",
            "--checkpoint",
            "m.pth",
            "--left",
            "l.png",
            "--right",
            "r.png",
            "--out",
            "d.pfm",
            "--iters",
            "2",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0 and (tmp_path / "d.pfm").is_file(), res.stderr[-2000:]
    res = train_cli(tiny_dataset, "run", cwd=tmp_path)
    assert res.returncode == 0 and (tmp_path / "run" / "checkpoints" / "model_0000001.pth").is_file(), res.stderr[-2000:]


def test_subcommands_import_helpers_not_each_other():
    """The dispatcher (clearstereo.cli) imports the subcommands, never the other way round; a subcommand module
    takes shared arguments from clearstereo.cliargs and library code from its packages, not from another
    package's cli.py."""
    for path in python_files(*SOURCE_DIRS):
        rel = str(path.relative_to(ROOT))
        own = f"clearstereo.{path.relative_to(ROOT).parts[0]}.cli"
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            else:
                continue
            for module in names:
                if rel != "clearstereo/__main__.py":
                    assert module != "clearstereo.cli", f"{rel} imports the dispatcher"
                if module.endswith(".cli") and module != "clearstereo.cli" and rel != "clearstereo/cli.py":
                    assert module == own, f"{rel} imports {module}"


def test_the_readme_layout_table_lists_every_module_and_no_other():
    """The README's layout table names, per folder, exactly the modules it holds (sub-packages as `backends/x`):
    a module added, removed or renamed without the table fails here."""
    import re

    text = (ROOT / "docs" / "contributing.md").read_text()
    table = text[text.index("| folder | package | modules |") : text.index("Plus `configs/`")]
    rows = [r for r in table.splitlines() if r.startswith("| `")]
    assert [re.match(r"\| `([^`]+)/`", r).group(1) for r in rows] == list(SOURCE_DIRS)
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        folder = ROOT / cells[0].strip("`/")
        listed = re.findall(r"`([^`]+)`", cells[2])
        on_disk = [p.relative_to(folder).with_suffix("").as_posix() for p in sorted(folder.rglob("*.py"))]
        on_disk = [m for m in on_disk if m.split("/")[-1] not in ("__init__", "__main__") and "__pycache__" not in m]
        assert sorted(listed) == sorted(on_disk), (
            f"README layout, {cells[0]}: missing {sorted(set(on_disk) - set(listed))}, not there {sorted(set(listed) - set(on_disk))}"
        )
