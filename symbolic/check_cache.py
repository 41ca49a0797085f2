"""Cache of assumption reports (:func:`symbolic.assumptions.check_assumptions`).

Key: SHA-256 of the spec's content as far as the checks read it (dynamics, N, state,
every cost, the swarm and potential, the law, t_end, checks.x_box, explicit initial
positions; not the name, the gains α and β, dt, seed, integrator or recording), plus a
hash of the checking code (the source of every module the verdicts come from, and the
versions of tvswarm, SymPy and python-flint) — a code change invalidates every entry.

* in-process: a dict keyed by that hash (derive, simulate and check in one process, and
  ``run_spec`` given a Derivation, compute the report once);
* on disk: one JSON file per key in ``$TVSWARM_CACHE`` (default
  ``$XDG_CACHE_HOME/tvswarm`` or ``~/.cache/tvswarm``), subfolder ``assumptions``.  A file
  stores its key and a SHA-256 of its payload; a file that does not parse, has another
  key or checksum, or whose payload does not fit the derivation is ignored and rewritten
  (never trusted).  Writes go to a temporary file in the same folder and are moved into
  place with ``os.replace``, so concurrent writers never leave a torn file.
  ``TVSWARM_CACHE=off`` disables the disk cache (the in-process cache stays).

Verdicts only are stored (strings, booleans); σ and g_i(t) are recomputed from the
derivation on a hit, never parsed from the file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

FORMAT = 1
_MEMO: dict = {}
_MEMO_MAX = 64
_CODE_HASH: str | None = None

#: modules whose source decides the verdicts (relative to the symbolic package)
CODE_FILES = ("assumptions.py", "convexity.py", "check_cache.py", "diagnostics.py",
              "defswarm.py", "derive.py", "potential.py", "spacing.py", "geometry.py", "spec.py",
              "expr.py", "law", "program.py", "intervals")

#: simulation / gain fields the checks never read (changing them keeps the cache entry)
_IGNORED_SIM = {"dt": 0.0, "seed": 0, "initial_box": 0.0, "velocities": None,
                "integrator": "", "record_every": 0}


def code_hash() -> str:
    """SHA-256 of the checking code and the library versions (computed once per process)."""
    global _CODE_HASH
    if _CODE_HASH is None:
        h = hashlib.sha256()
        here = Path(__file__).resolve().parent
        for name in CODE_FILES:
            p = here / name
            files = sorted(p.rglob("*.py")) if p.is_dir() else [p]
            for f in files:
                h.update(str(f.relative_to(here)).encode())
                h.update(f.read_bytes())
        h.update(_versions().encode())
        _CODE_HASH = h.hexdigest()
    return _CODE_HASH


def _versions() -> str:
    from importlib import metadata
    out = []
    for dist in ("tvswarm", "sympy", "python-flint"):
        try:
            out.append(f"{dist}={metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            out.append(f"{dist}=?")
    return ";".join(out)


def _canon(obj):
    """A deterministic JSON-able form (sets sorted; no hash-seed dependent order)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return [type(obj).__name__] + [[f.name, _canon(getattr(obj, f.name))]
                                       for f in dataclasses.fields(obj)]
    if isinstance(obj, (set, frozenset)):
        return sorted((_canon(x) for x in obj), key=lambda c: json.dumps(c, sort_keys=True))
    if isinstance(obj, (list, tuple)):
        return [_canon(x) for x in obj]
    if isinstance(obj, dict):
        return sorted(([_canon(k), _canon(v)] for k, v in obj.items()),
                      key=lambda c: json.dumps(c, sort_keys=True))
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    if isinstance(obj, float):
        return repr(obj)
    return [type(obj).__name__, repr(obj)]


def spec_key(problem) -> str:
    """SHA-256 of the spec content the checks read, and of the checking code."""
    sim = dataclasses.replace(problem.simulation, **_IGNORED_SIM)
    gains = dataclasses.replace(problem.gains, alpha=0.0, beta=0.0)
    content = dataclasses.replace(problem, name="", source="", simulation=sim, gains=gains)
    doc = json.dumps([FORMAT, code_hash(), _canon(content)], sort_keys=True)
    return hashlib.sha256(doc.encode()).hexdigest()


def cache_dir() -> Path | None:
    """The disk cache folder, or None when ``TVSWARM_CACHE=off``."""
    env = os.environ.get("TVSWARM_CACHE")
    if env is not None and env.strip().lower() in ("off", "0", "no", "none"):
        return None
    if env:
        base = Path(env).expanduser()
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "tvswarm"
    return base / "assumptions"


def _digest(payload) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def load(key: str):
    """The payload stored for ``key``, or None (missing, unreadable or not consistent)."""
    d = cache_dir()
    if d is None:
        return None
    try:
        doc = json.loads((d / f"{key}.json").read_text(encoding="utf-8"))
        if doc.get("format") != FORMAT or doc.get("key") != key:
            return None
        payload = doc["payload"]
        return payload if doc.get("sha256") == _digest(payload) else None
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None


def store(key: str, payload) -> bool:
    """Write ``payload`` for ``key`` atomically (temp file + os.replace); False on failure
    (an unwritable cache is not an error: the checks just run again next time)."""
    d = cache_dir()
    if d is None:
        return False
    doc = {"format": FORMAT, "key": key, "sha256": _digest(payload), "payload": payload}
    tmp = None
    try:
        d.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key[:16]}-", suffix=".tmp", dir=d)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(doc, fh)
        os.replace(tmp, d / f"{key}.json")
        return True
    except OSError:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        return False


def clear_memory() -> None:
    """Forget the in-process reports and per-Hessian verdicts (tests, benchmarks)."""
    _MEMO.clear()
    from . import assumptions
    assumptions._AS1_CACHE.clear()
    assumptions._G_CACHE.clear()


def peek(der, revive):
    """The report stored for ``der``'s spec (in-process or on disk), or None; computes
    nothing (a caller can then run cheap guards before the checks)."""
    key = spec_key(der.problem)
    rep = _MEMO.get(key)
    if rep is None:
        payload = load(key)
        if payload is not None:
            try:
                rep = revive(der, payload)
            except (KeyError, TypeError, ValueError, IndexError, AttributeError):
                return None
            _remember(key, rep)
    return rep


def _remember(key, rep) -> None:
    if len(_MEMO) >= _MEMO_MAX:
        _MEMO.pop(next(iter(_MEMO)))
    _MEMO[key] = rep


def cached_report(der, compute, to_payload, revive):
    """``compute(der)``, or the report stored for the same key (in-process, then disk)."""
    key = spec_key(der.problem)
    rep = _MEMO.get(key)
    if rep is not None:
        return rep
    payload = load(key)
    if payload is not None:
        try:
            rep = revive(der, payload)
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            print(f"tvswarm: ignoring a bad assumption-cache entry {key[:12]} "
                  f"({type(exc).__name__}); recomputing", file=sys.stderr)
            rep = None
    if rep is None:
        from .guard import unknown_count
        before = unknown_count()
        rep = compute(der)
        if unknown_count() == before:
            store(key, to_payload(rep))
        # else a guarded step ran out (budget, size): kept for this process (one command,
        # one budget), never on disk as the answer for the next command
    _remember(key, rep)
    return rep
