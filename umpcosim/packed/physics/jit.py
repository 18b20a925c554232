"""numba's njit for the physics kernels, with its cache where FMUs can share it.

Without numba the decorated functions run as plain Python (correct, much slower).

"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

# what an FMU's instances log at warning severity about the cache (umpcosim.packed.slave)
CACHE_WARNINGS: list[str] = []


def cache_problem(folder) -> str | None:
    """Why numba cannot keep compiled code in `folder` (made if missing), or None: the check
    numba makes before it uses a cache folder (it then falls back, silently, to a folder of its
    own, which inside an FMU is the FMU's new temporary folder: it compiles again every run)."""
    try:
        os.makedirs(folder, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as e:
        return e.strerror or str(e)
    return None


def cache_warning(folder, problem: str) -> str:
    """The one line saying so, and how to point the cache elsewhere."""
    return (f"the cache of compiled code {folder} cannot be written ({problem}), so numba compiles the kernels "
            "again in every run (10 s or more); set UMPCOSIM_CACHE_DIR to a writable folder to keep them")

try:
    from numba import njit
except ImportError:  # pragma: no cover - exercised only where numba is missing
    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


def _cache_in_user_folder():
    """Inside an FMU (the packed package, this module's parent, beside a BUILD_ID), keep numba's compiled code in the user's cache
    folder, ~/.cache/umpcosim/numba/BUILD_ID ($UMPCOSIM_CACHE_DIR/numba/BUILD_ID if that is set), instead of beside this file: importers unzip an
    FMU into a new folder each time, and numba's own cache is per folder. The cache entries
    are still checked against a hash of this file. Any failure leaves numba's default."""
    build_id = Path(__file__).resolve().parent.parent / "BUILD_ID"
    if not build_id.is_file():
        return
    try:
        from numba.core import caching
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
        root = (Path(os.environ["UMPCOSIM_CACHE_DIR"]) if os.environ.get("UMPCOSIM_CACHE_DIR") else
                Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "umpcosim") / "numba"
        folder = str(root / build_id.read_text().strip())
        problem = cache_problem(folder)
        if problem:
            CACHE_WARNINGS[:] = [cache_warning(root, problem)]
        here = os.path.realpath(os.path.dirname(__file__))

        class PackedLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
            def __init__(self, py_func, py_file):
                self._py_file = py_file
                self._lineno = py_func.__code__.co_firstlineno

            def get_cache_path(self):
                return folder

            @classmethod
            def from_function(cls, py_func, py_file):
                if os.path.realpath(os.path.dirname(py_file)) != here:
                    return None
                return super().from_function(py_func, py_file)

        if not any(c.__name__ == "PackedLocator" and getattr(c, "folder", None) == folder
                   for c in impl._locator_classes):
            PackedLocator.folder = folder
            impl._locator_classes.insert(0, PackedLocator)
    except Exception:  # noqa: BLE001 - an unknown numba version: its default cache applies
        return


_cache_in_user_folder()
