"""Regenerate (or check) the committed C under ``generated/``.

    python -m codegen.regenerate            rewrite generated/<example>/<backend>/
    python -m codegen.regenerate --check    compare only; exit 1 listing differing
                                            files and a unified diff of the first

The examples are ``examples/paper_single.toml`` and ``examples/paper_double.toml``;
the backends are those of :data:`codegen.emit.BACKENDS`.  A backend's folder holds
exactly the files the backend writes: stale files are removed on regeneration and
reported by ``--check``.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from codegen.emit import BACKENDS, backend_config
from codegen.emit import render as _render

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES: tuple[str, ...] = ("paper_single", "paper_double", "weighted_params")
#: examples whose compiled-in form (``--constants compiled``, codegen.c.params) is also
#: committed, as generated/<example>/<backend>-compiled/
COMPILED_EXAMPLES: tuple[str, ...] = ("paper_single", "paper_double")
# build products a user may leave next to the generated files (``make`` in a
# backend folder); they are neither compared nor removed
BUILD_PRODUCTS: tuple[str, ...] = (".o", ".a", ".so", ".dylib", ".dll", ".obj", ".lib")


@dataclass(frozen=True)
class Target:
    example: str
    backend: str
    spec: Path
    folder: Path          # generated/<example>/<backend>[-compiled]
    constants: str = "runtime"


def targets(root: Path = ROOT, backends: Sequence[str] = BACKENDS) -> list[Target]:
    out = [Target(ex, b, root / "examples" / f"{ex}.toml", root / "generated" / ex / b)
           for ex in EXAMPLES for b in backends]
    out += [Target(ex, b, root / "examples" / f"{ex}.toml",
                   root / "generated" / ex / f"{b}-compiled", "compiled")
            for ex in COMPILED_EXAMPLES for b in backends]
    return out


def render(derivation, backend: str, constants: str = "runtime") -> dict[str, bytes]:
    """The files ``backend`` writes for ``derivation``: relative path -> bytes."""
    files = _render(derivation, dataclasses.replace(backend_config(backend), constants=constants))
    return {name: files[name].encode("ascii") for name in sorted(files)}


def _is_build_product(p: Path) -> bool:
    return p.suffix in BUILD_PRODUCTS


def committed(folder: Path) -> dict[str, bytes]:
    """The files in ``folder`` (build products excluded)."""
    if not folder.is_dir():
        return {}
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file() and not _is_build_product(p)}


def differences(expected: dict[str, bytes], actual: dict[str, bytes]) -> list[str]:
    """Relative paths that differ between generated (``expected``) and committed
    (``actual``) files, with a reason."""
    out = []
    for name in sorted(set(expected) | set(actual)):
        if name not in actual:
            out.append(f"{name} (missing)")
        elif name not in expected:
            out.append(f"{name} (stale: no longer generated)")
        elif expected[name] != actual[name]:
            out.append(f"{name} (content differs)")
    return out


def unified_diff(expected: dict[str, bytes], actual: dict[str, bytes], label: str = "",
                 max_lines: int = 200) -> str:
    """A unified diff (committed -> generated) of the first file that differs, at
    most ``max_lines`` lines (a note says when it was cut); "" if none differs."""
    for name in sorted(set(expected) | set(actual)):
        old, new = actual.get(name), expected.get(name)
        if old == new:
            continue
        a = (old or b"").decode("ascii", "replace").splitlines(keepends=True)
        b = (new or b"").decode("ascii", "replace").splitlines(keepends=True)
        path = f"{label}/{name}" if label else name
        lines = list(difflib.unified_diff(a, b, f"{path} (committed)", f"{path} (generated now)"))
        if not lines:  # same text, different bytes (e.g. a missing final newline)
            lines = [f"--- committed/{path}\n", f"+++ generated/{path}\n",
                     "(the files differ only in bytes that splitlines hides)\n"]
        text = "".join(ln if ln.endswith("\n") else ln + "\n\\ No newline at end of file\n"
                       for ln in lines[:max_lines])
        if len(lines) > max_lines:
            text += f"... diff cut after {max_lines} of {len(lines)} lines\n"
        return text
    return ""


def write(folder: Path, files: dict[str, bytes]) -> list[Path]:
    """Make ``folder`` hold exactly ``files`` (unchanged files are not rewritten)."""
    folder.mkdir(parents=True, exist_ok=True)
    for p in sorted(folder.rglob("*"), reverse=True):
        rel = p.relative_to(folder).as_posix()
        if p.is_file() and rel not in files and not _is_build_product(p):
            p.unlink()
    written = []
    for rel, data in sorted(files.items()):
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_bytes() != data:
            path.write_bytes(data)
            written.append(path)
    return written


def _derivations(root: Path) -> dict[str, object]:
    from symbolic.derive import derive
    from symbolic.spec import load_spec
    return {ex: derive(load_spec(root / "examples" / f"{ex}.toml")) for ex in EXAMPLES}


def run(check: bool, root: Path = ROOT, out=sys.stdout) -> int:
    if check:
        return _run(check, root, out, root / "generated")
    # generated/ is updated in a temporary sibling copy and swapped in at the end, so an
    # interrupted or failing run never leaves it partly overwritten (codegen.atomic)
    from codegen.atomic import atomic_output
    with atomic_output(root / "generated", copy_existing=True) as tmp:
        return _run(check, root, out, tmp)


def _run(check: bool, root: Path, out, base: Path) -> int:
    ders = _derivations(root)
    bad: list[str] = []
    first_diff = ""
    for backend in BACKENDS:
        for t in targets(root, (backend,)):
            files = render(ders[t.example], backend, t.constants)
            rel = t.folder.relative_to(root).as_posix()
            if check:
                old = committed(t.folder)
                for d in differences(files, old):
                    bad.append(f"{rel}/{d}")
                if not first_diff:
                    first_diff = unified_diff(files, old, rel)
            else:
                changed = write(base / t.folder.relative_to(root / "generated"), files)
                print(f"{rel}: {len(files)} files, {len(changed)} rewritten", file=out)
    if check:
        if bad:
            print("generated/ is out of date (run: python -m codegen.regenerate):", file=out)
            for b in bad:
                print(f"  {b}", file=out)
            print("first difference:", file=out)
            print(first_diff, end="", file=out)
            return 1
        print("generated/ is up to date", file=out)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m codegen.regenerate",
                                 description="Regenerate the committed C under generated/ "
                                             "from examples/*.toml.")
    ap.add_argument("--check", action="store_true",
                    help="compare instead of writing; exit 1 listing the differing files "
                         "and a unified diff of the first")
    args = ap.parse_args(argv)
    return run(args.check)


if __name__ == "__main__":
    sys.exit(main())
