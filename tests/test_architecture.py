"""Imports follow the data flow, and heavy libraries load only in the subcommand that needs them."""
import ast
import subprocess
import sys

import pytest

from conftest import ROOT

FORBIDDEN = {
    "scenes": {"render", "model", "training", "cli"},
    "materials": {"render", "model", "training", "cli"},
    "model": {"training", "render", "scenes", "materials", "cli"},
    "render": {"training", "model", "cli"},
    "confschema": {"scenes", "materials", "render", "model", "training", "cli"},
}


def imported_packages(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_import_directions(package):
    for path in (ROOT / package).rglob("*.py"):
        bad = set(imported_packages(path)) & FORBIDDEN[package]
        assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}"


def test_no_heavy_imports_at_cli_start(tiny_dataset, tmp_path):
    code = ("import sys; from cli.main import main; rc = main(['preview', sys.argv[1], '--out', sys.argv[2]]);"
            "heavy = [m for m in ('torch', 'mitsuba', 'bpy') if m in sys.modules]; print(heavy); sys.exit(rc or bool(heavy))")
    res = subprocess.run([sys.executable, "-c", code, str(tiny_dataset), str(tmp_path / "p.png")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    code = "import sys; from cli.main import build_parser; build_parser(); print([m for m in ('torch', 'mitsuba', 'bpy') if m in sys.modules])"
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr
