"""The house rules of the package layout (docs/architecture.md), checked on the source."""

from __future__ import annotations

import ast
import io
import re
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest

import ivsrc

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "ivsrc"
CONSTANTS = SRC / "constants.py"
#: The paper's numbers as code writes them: gains by keyword or as a positional
#: triple, the sample time, the target in degrees and the paper's kappa.
PAPER_PATTERNS = [
    r"\bkx1\s*=\s*20(\.0*)?\b(?!\.)", r"\bkx2\s*=\s*10(\.0*)?\b(?!\.)",
    r"\bdelta\s*=\s*0?\.050*\b", r"\b20(\.0*)?\s*,\s*10(\.0*)?\s*,\s*0?\.050*\b",
    r"(?<![\d.])0?\.0020*\b", r"\b90(\.0*)?\s*,\s*-\s*60(\.0*)?\b", r"\b2\.7150*\b",
]
MAX_FUNCTION_LINES = 60


def code_files() -> list[Path]:
    folders = [SRC, ROOT / "tests", ROOT / "benchmarks", ROOT / "examples"]
    return sorted(p for f in folders for p in f.rglob("*.py") if p != CONSTANTS)


def code_only(path: Path) -> str:
    """The file with its strings and comments blanked out (docstrings say numbers freely)."""
    out = []
    tokens = tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
    for tok in tokens:
        if tok.type in (tokenize.STRING, tokenize.COMMENT) or tok.type == getattr(
                tokenize, "FSTRING_MIDDLE", -1):
            continue
        out.append(tok.string)
    return " ".join(out)


def test_paper_numbers_are_typed_only_in_their_home():
    """No code outside ivsrc/constants.py types the paper's gains, sample time, target or kappa."""
    hits = []
    for path in code_files():
        text = code_only(path)
        hits += [f"{path.relative_to(ROOT)}: {m.group(0)!r}" for pat in PAPER_PATTERNS
                 for m in re.finditer(pat, text)]
    assert not hits, "paper numbers outside constants.py:\n" + "\n".join(hits)


def test_the_paper_number_check_catches_a_typed_gain(tmp_path):
    """The check above is not vacuous: a file typing kx1=20 or h = 0.002 is caught."""
    bad = tmp_path / "bad.py"
    bad.write_text("f(kx1=20.0, h = 0.002)  # kx2=10 in a comment is fine\n")
    text = code_only(bad)
    found = [p for p in PAPER_PATTERNS if re.search(p, text)]
    assert len(found) == 2


def test_no_function_in_src_is_over_60_lines():
    """Every function and method in src/ has at most 60 lines (docstring included)."""
    long = []
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(SRC)}:{node.lineno} {node.name} ({lines})")
    assert not long, long


def test_every_public_name_resolves():
    """Each name in ivsrc.__all__ is importable from the package (lazily)."""
    missing = [name for name in ivsrc.__all__ if getattr(ivsrc, name, None) is None]
    assert not missing
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        ivsrc.nope  # noqa: B018


@pytest.mark.parametrize("module,absent", [
    ("ivsrc.analysis.theorems", ["pinocchio", "numba", "meshcat", "ivsrc.sim.simulate",
                                 "ivsrc.viz.viewer"]),
    ("ivsrc", ["numpy", "pinocchio", "numba", "ivsrc.control"]),
    ("ivsrc.control.controller", ["meshcat", "matplotlib", "ivsrc.sim", "ivsrc.analysis"]),
])
def test_imports_are_lazy(module, absent):
    """Importing a module loads nothing above it (and ``import ivsrc`` loads almost nothing)."""
    code = (f"import sys, {module}; print(' '.join(m for m in {absent!r} "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.strip()
    assert out == ""


def test_every_subpackage_is_packaged():
    """pyproject.toml lists every package under src/ivsrc, so a plain pip install has them all."""
    block = re.search(r"^packages = \[(.*?)\]", (ROOT / "pyproject.toml").read_text(),
                      re.S | re.M)
    assert block is not None
    listed = set(re.findall(r'"([\w.]+)"', block.group(1)))
    present = {".".join(p.parent.relative_to(SRC.parent).parts) for p in SRC.rglob("__init__.py")}
    assert present <= listed, sorted(present - listed)


#: How a path outside the repository shows up in text: the sibling folder the
#: repository was written beside, an absolute path of the machine it was built on.
#: (Assembled from parts, so that this file does not itself read as such a citation.)
_SIBLING, _NOTES, _MACHINE = "shared", r"NOTES\.md", "work"
OUTSIDE = re.compile(rf"\.\./{_SIBLING}|\b{_SIBLING}/paper\b|/{_MACHINE}/|/home/\w+/|\b{_NOTES}\b")


#: What a plain copy of the tree holds that is not the project's own (outputs, installs, caches).
NOT_OURS = {".git", ".venv", "build", "dist", "__pycache__", ".pytest_cache", ".ruff_cache",
            ".mypy_cache", ".hypothesis", "notebook_output", "_build", "out"}


def tracked_text_files() -> list[Path]:
    """Every text file of the project: git's list in a checkout, else the tree's own files.

    Binary files (figures) are skipped; in a plain copy (no git), installs, caches and
    outputs are left out by name.
    """
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if listed.returncode == 0 and (ROOT / ".git").exists():
        paths = [ROOT / name for name in listed.stdout.split()]
    else:
        paths = [p for p in ROOT.rglob("*") if p.is_file() and not NOT_OURS.intersection(
            p.relative_to(ROOT).parts) and not p.name.endswith(".egg-info")
            and ".egg-info" not in str(p)]
    out = []
    for path in paths:
        data = path.read_bytes() if path.is_file() else b""
        if b"\0" not in data[:8192]:
            out.append(path)
    return out


def test_no_file_cites_a_path_outside_the_repository():
    """No tracked file points at a folder beside the repository or a machine path."""
    hits = [f"{p.relative_to(ROOT)}:{n}: {line.strip()}" for p in tracked_text_files()
            for n, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
            if OUTSIDE.search(line)]
    assert not hits, "\n".join(hits)


def test_the_project_files_are_found_without_git(tmp_path):
    """In a plain copy of the tree (no .git), the file list is the tree's own files."""
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(*NOT_OURS, "*.egg-info"))
    code = ("import sys; sys.path.insert(0, 'tests'); import test_layout as t; "
            "print(len(t.tracked_text_files()))")
    run = subprocess.run([sys.executable, "-c", code], cwd=copy, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert int(run.stdout) > 100 and not (copy / ".git").exists()


CLI = SRC / "cli"
#: The parser's modules, which the command line may import though their names are private.
PARSER = {"ivsrc._parser", "ivsrc._choices"}
MAX_CLI_LINES = 300


def _cli_imports() -> list[tuple[str, str, str]]:
    """``(file, module, name)`` of every import of ivsrc in the command line's package."""
    out = []
    for path in CLI.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and \
                    node.module.split(".")[0] == "ivsrc":
                out += [(path.name, node.module, a.name) for a in node.names]
            elif isinstance(node, ast.Import):
                out += [(path.name, a.name, "") for a in node.names
                        if a.name.split(".")[0] == "ivsrc"]
    return out


def test_the_cli_imports_the_public_api_and_the_parser_only():
    """cli/ reaches no private module or name of ivsrc but the parser's (relative: its own)."""
    bad = [f"{f}: from {m} import {n}" for f, m, n in _cli_imports()
           if m not in PARSER and (any(part.startswith("_") for part in m.split("."))
                                    or n.startswith("_"))]
    assert _cli_imports() and not bad, bad


def test_no_cli_module_is_over_300_lines():
    """Each command's module maps flags, calls the library and formats: at most 300 lines."""
    long = {p.name: n for p in CLI.glob("*.py") if (n := len(p.read_text().splitlines())) >
            MAX_CLI_LINES}
    assert not long, long


def test_the_cli_writes_no_attribute_of_its_arguments():
    """``args`` is read, never written (no ``args.x = ...`` and no setattr(args, ...))."""
    bad = []
    for path in CLI.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            targets = node.targets if isinstance(node, ast.Assign) else (
                [node.target] if isinstance(node, (ast.AugAssign, ast.AnnAssign)) else [])
            bad += [f"{path.name}:{node.lineno}" for t in targets
                    if isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name)
                    and t.value.id == "args"]
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "setattr" and \
                    isinstance(node.args[0], ast.Name) and node.args[0].id == "args":
                bad.append(f"{path.name}:{node.lineno}")
    assert not bad, bad
