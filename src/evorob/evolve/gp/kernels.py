"""The per-case interpreter of a domain: built from a template, cached on disk, errors explained.

numba caches a compiled function only when the functions it calls are
globals of its module (closure variables carry a per-process id into the
cache key). So for each domain this module writes a small Python module:
the text of :mod:`evorob.evolve.gp.percase` with its hook block replaced by
imports of the domain's hooks (wrapped to the agent signatures when the
domain is a plain :class:`~evorob.evolve.gp.domain.Domain`), imports it,
and numba caches its kernel next to it (``cache=True``). The file name is a
hash of the template, the hooks' names, the full source of every module
that defines a hook and of :mod:`~evorob.evolve.gp.vectorized` (whose
helpers the template inlines), and the numba and Python versions: editing a hook's
module gives a new file and a fresh compile. (As with any numba cache, a
change to a jitted helper *in another module* that a hook calls is not
seen: clear the directory then.)

The directory is ``$EVOROB_KERNEL_DIR``, else ``$NUMBA_CACHE_DIR/evorob-gp``,
else ``~/.cache/evorob/gp-kernels``. Hooks that cannot be imported by name
(defined in ``__main__``, in a function, or the directory is not writable)
get the same kernel compiled in memory, once per process.

When the kernel does not compile, :func:`explain` compiles each hook on its
own with the argument types the interpreter passes and raises
:class:`HookError` naming the hook, the types and the likely cause.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import re
import sys
from pathlib import Path
from typing import Any

import numba as nb
from numba import types

from evorob.errors import ConfigError
from evorob.evolve.gp import percase, vectorized
from evorob.evolve.gp.domain import Domain
from evorob.io import atomic_write_text

__all__ = ["HookError", "check_hooks", "explain", "kernel_dir", "kernel_for"]

_BEGIN, _END = "# <hooks>\n", "# </hooks>\n"

# Each hook: its parameters without ``agent`` (a plain domain's), and with it.
_PARAMS = {
    "terminal": "k, case, state, {}data",
    "function": "k, a0, a1, a2, a3, case, state, {}data",
    "loop_begin": "k, case, state, {}data",
    "loop_step": "k, step, case, state, {}data",
    "reset": "case, agent, data",
    "done": "case, agent, data",
}
_NO_AGENT = {"reset": "return None", "done": "return False"}


class HookError(ConfigError):
    """A domain hook does not compile with the arguments the interpreter passes."""


def kernel_dir() -> Path:
    """Where generated kernel modules (and numba's cache of them) live."""
    if os.environ.get("EVOROB_KERNEL_DIR"):
        return Path(os.environ["EVOROB_KERNEL_DIR"])
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "evorob-gp"
    return Path.home() / ".cache" / "evorob" / "gp-kernels"


def _template() -> tuple[str, str]:
    text = Path(percase.__file__).read_text()
    head, rest = text.split(_BEGIN, 1)
    _, tail = rest.split(_END, 1)
    return head, tail


def _check_jitted(domain: Domain) -> None:
    for name, hook in zip(domain.hook_names, domain.hooks):
        if not hasattr(hook, "py_func"):
            raise HookError(
                f"domain {domain.name!r}: hook {name} ({getattr(hook, '__qualname__', hook)}) "
                "is not a numba.njit function; decorate it with @numba.njit(cache=True) "
                "(plain Python hooks run on the ReferenceInterpreter only)"
            )


def _importable(hook: Any) -> tuple[str, str] | None:
    """``(module, qualname)`` by which ``hook`` can be imported again, or None."""
    fn = hook.py_func
    module, qual = fn.__module__, fn.__qualname__
    if module == "__main__" or "<locals>" in qual:
        return None
    try:
        obj: Any = importlib.import_module(module)
        for part in qual.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        return None
    return (module, qual) if obj is hook else None


def _header(domain: Domain, refs: list[str], cache: bool) -> str:
    """The hook block: ``refs[i]`` is the expression that gives hook ``i``."""
    lines = [f"CACHE = {cache}", f"AGENT = {domain.is_agent}"]
    for name, ref in zip(domain.hook_names, refs):
        lines.append(f"_{name} = nb.njit(inline='always')({ref}.py_func)")
    for name in ("terminal", "function", "loop_begin", "loop_step", "reset", "done"):
        params = _PARAMS[name]
        lines += ["", "", "@nb.njit(inline='always')"]
        if name in _NO_AGENT and not domain.is_agent:
            lines += [f"def {name}({params}):", f"    {_NO_AGENT[name]}"]
        elif domain.is_agent:
            lines += [f"def {name}({params.format('agent, ')}):"]
            lines += [f"    return _{name}({params.format('agent, ')})"]
        else:
            lines += [f"def {name}({params.format('agent, ')}):"]
            lines += [f"    return _{name}({params.format('')})"]
    return "\n".join(lines) + "\n\n\n"


def _source_key(hooks: tuple, where: list[tuple[str, str]], head: str, tail: str) -> str:
    h = hashlib.sha256()
    for part in (head, tail, nb.__version__, sys.version):
        h.update(part.encode())
    # The template inlines the vectorised kernel's helpers (store_branch...):
    # numba's cache of the generated module would not see them change.
    h.update(Path(vectorized.__file__).read_bytes())
    for module, qual in where:
        h.update(f"{module}:{qual}".encode())
        source = inspect.getsourcefile(sys.modules[module])
        h.update(Path(source).read_bytes() if source else b"")
    return h.hexdigest()[:20]


def _load_cached(domain: Domain, head: str, tail: str) -> Any | None:
    where = [_importable(hook) for hook in domain.hooks]
    if any(w is None for w in where):
        return None
    refs = [f"_import({m!r}).{q}" for m, q in where]
    text = (
        head
        + "from importlib import import_module as _import\n\n"
        + _header(domain, refs, True)
        + tail
    )
    key = _source_key(domain.hooks, where, head, tail)
    name = f"evorob_gp_kernel_{key}"
    if name in sys.modules:
        return sys.modules[name].run_mixed
    path = kernel_dir() / f"{name}.py"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:
            atomic_write_text(path, text)
    except OSError:
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module.run_mixed


def _build_in_memory(domain: Domain, head: str, tail: str) -> Any:
    refs = [f"_hooks[{i}]" for i in range(len(domain.hooks))]
    text = head + _header(domain, refs, False) + tail
    namespace: dict[str, Any] = {"_hooks": domain.hooks, "__name__": "evorob_gp_kernel_local"}
    exec(compile(text, f"<evorob gp kernel of domain {domain.name}>", "exec"), namespace)
    return namespace["run_mixed"]


_KERNELS: dict[tuple, Any] = {}


def kernel_for(domain: Domain) -> Any:
    """The per-case driver ``run_mixed`` of a domain (see :mod:`evorob.evolve.gp.percase`).

    Built once per process and set of hooks; compiled on its first call (or
    loaded from numba's cache).

    Raises:
        HookError: a hook is not a ``numba.njit`` function.
    """
    key = (domain.is_agent, domain.hooks)
    if key not in _KERNELS:
        _check_jitted(domain)
        head, tail = _template()
        _KERNELS[key] = _load_cached(domain, head, tail) or _build_in_memory(domain, head, tail)
    return _KERNELS[key]


# --- explaining compile errors -------------------------------------------------

_ROW = types.Array(types.float64, 1, "C")
_ARG_TYPES = {
    "k": types.int64,
    "case": types.int64,
    "step": types.int64,
    "state": _ROW,
    "agent": _ROW,
    "a0": types.float64,
    "a1": types.float64,
    "a2": types.float64,
    "a3": types.float64,
}
_RETURNS = {
    "terminal": ("a number", (types.Number, types.Boolean)),
    "function": ("a number", (types.Number, types.Boolean)),
    "loop_begin": ("an integer (the number of steps)", (types.Integer, types.Boolean)),
    "done": ("a bool", (types.Boolean, types.Integer)),
}
_CAUSES = [
    (
        r"Untyped global name|Use of unsupported opcode|Cannot determine Numba type of <class 'function'>",
        "it calls a function or uses a global that numba cannot compile: make helpers "
        "@numba.njit too, and keep lists, dicts and objects out of hooks (pass arrays in data)",
    ),
    (
        r"Cannot determine Numba type|non-precise type pyobject|reflected list",
        "data holds something numba cannot type: pass a tuple of numpy arrays and numbers",
    ),
    (
        r"Cannot unify|Can't unify",
        "it returns values of different types on different paths: return a float "
        "(e.g. 0.0, not 0 or None) on every path",
    ),
    (
        r"too many positional arguments|missing a required argument|not enough arguments",
        "its parameters differ from the hook's signature",
    ),
    (
        r"No implementation of function|Invalid use of|has no attribute|getitem",
        "an operation on values of the wrong type (indexing data with a float, an attribute "
        "numpy arrays lack, a tuple index that is not a constant): check it against the types",
    ),
]


def _cause(message: str) -> str:
    for pattern, cause in _CAUSES:
        if re.search(pattern, message):
            return cause
    return "see numba's message above; the hook must compile in numba's nopython mode"


def _first_lines(message: str, n: int = 6) -> str:
    lines = [ln for ln in str(message).splitlines() if ln.strip()]
    return " | ".join(lines[:n])


_CHECKED: set[tuple] = set()


def check_hooks(domain: Domain, data: Any) -> None:
    """Compile each hook on its own for ``data`` and check what it returns (once per types).

    Each hook is compiled (numba's cache of the hook itself makes this cheap
    after the first process) with the argument types the interpreter passes
    (``k``, ``case``, ``step`` int64; ``state`` and ``agent`` float64 rows;
    ``a0``..``a3`` float64; ``data`` as numba types it), and its return type
    is checked: numba would otherwise accept, say, a terminal that returns
    ``None`` on one path.

    Raises:
        HookError: a hook that does not compile or returns the wrong type,
            naming the hook, the types and the likely cause.
    """
    try:
        data_type = nb.typeof(data)
    except ValueError as exc:
        raise HookError(
            f"domain {domain.name!r}: data of Python type {type(data).__name__} has no numba "
            f"type ({exc}); pass a tuple of numpy arrays and numbers"
        ) from None
    key = (domain.is_agent, domain.hooks, data_type)
    if key in _CHECKED:
        return
    _check_jitted(domain)
    for name, hook in zip(domain.hook_names, domain.hooks):
        if hook.py_func.__module__ == "evorob.evolve.gp.domain":  # a no-op default
            continue
        params = _PARAMS[name].format("agent, " if domain.is_agent else "")
        names = [x.strip() for x in params.split(",")]
        arg_types = tuple(data_type if p == "data" else _ARG_TYPES[p] for p in names)
        label = f"hook {name} ({hook.py_func.__qualname__}({params}))"
        try:
            hook.compile(arg_types)
            ret = hook.overloads[arg_types].signature.return_type
        except Exception as exc:  # numba raises many kinds; all mean "does not compile"
            raise HookError(
                f"domain {domain.name!r}: {label} does not compile with data of type "
                f"{data_type}: {_first_lines(exc)}. Likely cause: {_cause(str(exc))}"
            ) from None
        if name in _RETURNS and not isinstance(ret, _RETURNS[name][1]):
            raise HookError(
                f"domain {domain.name!r}: {label} returns {ret}; it must return "
                f"{_RETURNS[name][0]} on every path"
            )
    _CHECKED.add(key)


def explain(domain: Domain, data: Any, error: Exception) -> HookError:
    """A :class:`HookError` for a kernel that did not compile, naming the hook at fault."""
    try:
        check_hooks(domain, data)
    except HookError as exc:
        return exc
    return HookError(
        f"domain {domain.name!r}: the interpreter built around its hooks does not compile "
        f"with data of type {nb.typeof(data)} (each hook compiles on its own): "
        f"{_first_lines(error)}"
    )
