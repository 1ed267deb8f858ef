"""Loading of libmpc3_c through cffi's ABI mode (ffi.dlopen; nothing is compiled at import).

The declarations fed to ``ffi.cdef`` are exactly the text between the ``/* MPC3_CDEF_BEGIN */`` and
``/* MPC3_CDEF_END */`` markers of ``mpc3.h`` with the ``MPC3_API `` token removed, so the header stays
the one contract between C and Python.

Where the files are looked for, first match wins:

* library: ``$MPC3_LIBRARY`` if set (it must exist), else ``libmpc3_c.so`` in the installed package
  (``importlib.resources.files("mpc3_c")``, which also works for editable installs);
* header: ``$MPC3_HEADER`` if set, else ``mpc3.h`` next to the library, else in the package, else
  ``src/mpc3.h`` of a source checkout.

The library is loaded on first use, so ``import mpc3_c`` works (and pure-Python parts such as
:class:`mpc3_c.Options` can be built) even where the library is missing.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import threading
from importlib import resources
from pathlib import Path
from typing import Any, List, Optional, Tuple

import cffi

LIBRARY_ENV = "MPC3_LIBRARY"
HEADER_ENV = "MPC3_HEADER"
HEADER_NAME = "mpc3.h"

_CDEF_RE = re.compile(r"/\*\s*MPC3_CDEF_BEGIN\s*\*/(.*?)/\*\s*MPC3_CDEF_END\s*\*/", re.S)

_lock = threading.Lock()
_loaded: Optional[Tuple[cffi.FFI, Any, Path, Path]] = None
_exit_stack = contextlib.ExitStack()  # keeps as_file() extractions alive for the process


class LibraryNotFoundError(ImportError):
    """libmpc3_c.so or mpc3.h could not be found or loaded."""


def _library_names() -> List[str]:
    if sys.platform == "darwin":
        return ["libmpc3_c.dylib", "libmpc3_c.so"]
    if sys.platform == "win32":
        return ["mpc3_c.dll", "libmpc3_c.dll"]
    return ["libmpc3_c.so"]


def _package_file(name: str) -> Optional[Path]:
    """A real filesystem path to a file shipped in the mpc3_c package, or None."""
    try:
        ref = resources.files("mpc3_c").joinpath(name)
    except (ModuleNotFoundError, TypeError, ValueError):
        return None
    try:
        if not ref.is_file():
            return None
    except OSError:
        return None
    path = _exit_stack.enter_context(resources.as_file(ref))
    return Path(path)


def find_library() -> Path:
    """The path of the libmpc3_c shared library that will be (or was) loaded."""
    env = os.environ.get(LIBRARY_ENV)
    if env:
        path = Path(env).expanduser()
        if not path.is_file():
            raise LibraryNotFoundError(
                f"{LIBRARY_ENV}={env!r} does not name an existing file (expected a libmpc3_c.so)"
            )
        return path.resolve()
    for name in _library_names():
        path = _package_file(name)
        if path is not None:
            return path
    raise LibraryNotFoundError(
        "libmpc3_c.so was not found in the mpc3_c package; build and install it with "
        f"`pip install .` (or `make test`) from the repository, or set {LIBRARY_ENV} to its path"
    )


def find_header(library: Optional[Path] = None) -> Path:
    """The path of the mpc3.h whose CDEF section is handed to cffi."""
    env = os.environ.get(HEADER_ENV)
    if env:
        path = Path(env).expanduser()
        if not path.is_file():
            raise LibraryNotFoundError(f"{HEADER_ENV}={env!r} does not name an existing file")
        return path
    candidates: List[Path] = []
    if library is not None:
        candidates.append(Path(library).parent / HEADER_NAME)
    packaged = _package_file(HEADER_NAME)
    if packaged is not None:
        candidates.append(packaged)
    # A source checkout: python/mpc3_c/_ffi.py -> ../../src/mpc3.h
    candidates.append(Path(__file__).resolve().parents[2] / "src" / HEADER_NAME)
    for path in candidates:
        if path.is_file():
            return path
    raise LibraryNotFoundError(
        f"{HEADER_NAME} was not found (looked in: {', '.join(str(p) for p in candidates)}); "
        f"reinstall the package or set {HEADER_ENV}"
    )


def cdef_text(header_text: str) -> str:
    """The declarations between the CDEF markers of mpc3.h, with ``MPC3_API `` removed."""
    match = _CDEF_RE.search(header_text)
    if match is None:
        raise LibraryNotFoundError(
            f"{HEADER_NAME} has no /* MPC3_CDEF_BEGIN */ ... /* MPC3_CDEF_END */ section"
        )
    return match.group(1).replace("MPC3_API ", "")


def load() -> Tuple[cffi.FFI, Any]:
    """(ffi, lib), loading the library on the first call."""
    global _loaded
    if _loaded is not None:
        return _loaded[0], _loaded[1]
    with _lock:
        if _loaded is None:
            library = find_library()
            header = find_header(library)
            ffi = cffi.FFI()
            ffi.cdef(cdef_text(header.read_text(encoding="utf-8")))
            try:
                lib = ffi.dlopen(str(library))
            except OSError as exc:
                raise LibraryNotFoundError(f"cannot load {library}: {exc}") from exc
            check_struct_sizes(ffi, lib, library, header)
            _loaded = (ffi, lib, library, header)
    return _loaded[0], _loaded[1]


# mpc3_struct_sizes' order (mpc3.h)
_STRUCTS = ("mpc3_options", "mpc3_polytope", "mpc3_scale_factor_result", "mpc3_keepout_options",
            "mpc3_step_info")


def check_struct_sizes(ffi: cffi.FFI, lib: Any, library: Path, header: Path) -> None:
    """Refuse a library whose structs differ from the header's (built from another mpc3.h): cffi
    would lay the arguments out by the header, and the library read past them."""
    try:
        count = int(lib.mpc3_struct_sizes(ffi.NULL, 0))
    except AttributeError as exc:
        raise LibraryNotFoundError(
            f"{library} has no mpc3_struct_sizes (it was built before {header}); "
            "rebuild it (pip install .)"
        ) from exc
    sizes = ffi.new("int[]", max(count, 1))
    lib.mpc3_struct_sizes(sizes, count)
    for i, name in enumerate(_STRUCTS):
        if i >= count or int(sizes[i]) != ffi.sizeof(name):
            built = int(sizes[i]) if i < count else "absent"
            raise LibraryNotFoundError(
                f"{library} and {header} disagree on sizeof({name}): {built} in the library, "
                f"{ffi.sizeof(name)} in the header; rebuild the library from this header "
                "(pip install .)"
            )


def ffi() -> cffi.FFI:
    return load()[0]


def lib() -> Any:
    return load()[1]


def library_path() -> Path:
    """The path of the loaded library (loads it if needed)."""
    load()
    assert _loaded is not None
    return _loaded[2]


def header_path() -> Path:
    """The path of the header whose declarations were handed to cffi (loads it if needed)."""
    load()
    assert _loaded is not None
    return _loaded[3]
