"""Layers point one way: every import of a module (lazy ones inside functions too) names only
its own layer or those below it (ARCHITECTURE.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import pmcdt

SRC = Path(pmcdt.__file__).resolve().parent

#: Module prefixes each layer may not import.
ABOVE_GEOMETRY = ("pmcdt.io", "pmcdt.planarmap", "pmcdt.levels", "pmcdt.codec", "pmcdt.embed",
                  "pmcdt.pipeline", "pmcdt.verify", "pmcdt.render", "pmcdt.cli", "pmcdt.server",
                  "pmcdt.client", "pmcdt.tiles")
ABOVE_CODEC = ("pmcdt.io", "pmcdt.planarmap", "pmcdt.levels", "pmcdt.pipeline", "pmcdt.verify",
               "pmcdt.render", "pmcdt.cli", "pmcdt.server", "pmcdt.client", "pmcdt.tiles")
LAYERS = {
    "geometry": ([SRC / "geometry.py", SRC / "constrained.py", SRC / "conforming.py"],
                 ABOVE_GEOMETRY),
    "codec": ([SRC / "embed.py", *sorted((SRC / "codec").glob("*.py"))], ABOVE_CODEC),
}


def module_name(path: Path, root: Path = SRC) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported(path: Path, root: Path = SRC) -> set[str]:
    """Every module `path` (in the package at `root`) imports, relative imports resolved."""
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            base = base[:len(base) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
    return out


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_a_layer_imports_nothing_above_it(layer):
    files, forbidden = LAYERS[layer]
    found = [f"{module_name(p)} imports {m}" for p in files
             for m in sorted(imported(p)) if m.startswith(forbidden)]
    assert not found, found


def test_the_import_walk_sees_relative_and_lazy_imports(tmp_path):
    """The checker itself: a lazy relative import of the planar map from the codec is found."""
    fake = tmp_path / "pmcdt" / "codec" / "stream.py"
    fake.parent.mkdir(parents=True)
    fake.write_text((SRC / "codec" / "stream.py").read_text()
                    + "\n\ndef _f():\n    from ..planarmap import read\n")
    got = imported(fake, tmp_path / "pmcdt")
    assert {"pmcdt.codec.container", "pmcdt.geometry", "pmcdt.planarmap.read"} <= got


def test_the_compiled_core_calls_no_python_module_of_pmcdt():
    """The bindings are numpy in, numpy out: no binding imports a Python module of pmcdt."""
    for cpp in sorted((SRC / "_core").glob("*.[ch]pp")) if (SRC / "_core").exists() else []:
        assert "import_(\"pmcdt" not in cpp.read_text(), cpp.name
