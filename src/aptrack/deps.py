"""The package files a pipeline stage runs, derived from the imports (the Snakefile's code inputs).

A rule names the modules its stage calls; :func:`files` adds every package module those import,
directly or through others, at module level or inside a function, and the ``__init__.py`` of
every package on the way. A module added to the package and imported by a stage is therefore an
input of that stage's rule without any edit to the Snakefile, and a module no stage imports is
an input of none. :func:`command_modules` gives the modules a CLI subcommand imports itself (a
test checks that each rule names at least those). Nothing is imported: the files are parsed.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from functools import cache
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
NAME = PACKAGE.name


def module_file(module: str, package: Path = PACKAGE) -> Path | None:
    """The file of a dotted module name of the package (``aptrack.trackers.base``), or None.

    ``package`` is the package's folder (default: this one; the Snakefile names its own copy).
    """
    parts = module.split(".")
    if parts[0] != NAME:
        return None
    base = package.joinpath(*parts[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def module_name(path: Path, package: Path = PACKAGE) -> str:
    """The dotted name of a file of the package in the folder ``package``."""
    rel = path.resolve().relative_to(package.resolve().parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(node: ast.ImportFrom, package: str, root: Path) -> list[str]:
    """The package modules a ``from ... import ...`` names (the module, or its submodules)."""
    if node.level:
        base = package.split(".")
        base = base[: len(base) - (node.level - 1)]
        target = ".".join([*base, node.module] if node.module else base)
    else:
        target = node.module or ""
    found = []
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        found.append(sub if module_file(sub, root) else target)
    return found


def _imported(tree: ast.AST, package: str, root: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            out.update(_resolve(node, package, root))
    return {m for m in out if module_file(m, root)}


@cache
def _direct(path: Path, root: Path) -> frozenset[str]:
    """The package modules a file imports itself."""
    tree = ast.parse(path.read_text(), filename=str(path))
    if path.is_relative_to(root):
        name = module_name(path, root)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    else:
        package = NAME  # a script outside the package: only absolute imports resolve
    return frozenset(_imported(tree, package, root))


def _with_parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts) + 1)]


def entry_files(entry: str, base: Path | None = None, package: Path = PACKAGE) -> list[Path]:
    """The files an entry stands for.

    ``"x.py"`` is a module, ``"trackers"`` a subpackage's modules, a path with a ``/`` (relative
    to ``base``) a script outside the package.
    """
    if "/" in entry:
        return [(base or Path.cwd()) / entry]
    path = package / entry
    if path.is_dir():
        return sorted(path.glob("*.py"))
    return [path]


def files(
    *entries: str, base: Path | None = None, stop: Iterable[str] = (), package: Path = PACKAGE
) -> list[str]:
    """The package files the entries run: themselves and everything they import, transitively.

    Parameters
    ----------
    *entries
        Modules (``"scenario.py"``), subpackages (``"trackers"``) or scripts outside the
        package (``"notebooks/report.py"``, relative to ``base``; the script itself is not
        listed).
    base
        The folder script paths are relative to (the repository).
    stop
        Modules whose files are listed but whose imports are not followed.
    package
        The package's folder (default: this one, wherever it is imported from).
    """
    root = package.resolve()
    stop = set(stop)
    seen: set[Path] = set()
    todo: list[Path] = []
    for entry in entries:
        for path in entry_files(entry, base, root):
            if path.resolve().is_relative_to(root):
                todo.append(path.resolve())
            else:
                todo += [module_file(m, root) for m in _direct(path, root)]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        name = module_name(path, root)
        todo += [module_file(m, root) for m in _with_parents(name)]
        if name not in stop:
            todo += [module_file(m, root) for m in _direct(path, root)]
    return sorted(str(p) for p in seen)


def command_modules(command: str, package: Path = PACKAGE) -> set[str]:
    """The package modules the CLI subcommand ``command`` imports itself, helpers included.

    Its function is the one ``cli.COMMANDS`` names (``_cmd_<command>``, dashes as underscores);
    the module-level helpers of ``cli.py`` it calls are followed.
    """
    root = package.resolve()
    tree = ast.parse((root / "cli.py").read_text())
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    todo, seen, out = [f"_cmd_{command.replace('-', '_')}"], set(), set()
    while todo:
        name = todo.pop()
        if name in seen or name not in functions:
            continue
        seen.add(name)
        out |= _imported(functions[name], NAME, root)
        todo += [
            n.func.id
            for n in ast.walk(functions[name])
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
        ]
    return out
