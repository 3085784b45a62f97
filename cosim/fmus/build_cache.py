"""A per-user cache of built FMUs, keyed by a hash of everything the build reads, so only the first build of a
given source tree pays for the compilers.

Key: the bytes of every .py/.c/.h file under fmu_src/ and plants/ (the FMUs' sources and their builders), the
pythonfmu version (it writes the description the native twins start from), and each compiler found (resolved
path, size, modification time). Any edit, upgrade or new cross compiler is a new key: a stale FMU is never served.

Folder: $PHD_COSIM_CACHE_DIR, else $XDG_CACHE_HOME/phd-cosim, else ~/.cache/phd-cosim; PHD_COSIM_CACHE_DIR=off
turns the cache off. The cache holds binaries this process will load, so it is used only when every folder from
the cache root down is a real folder (no symbolic link) owned by this user and writable by no one else; else the
FMU is built as if there were no cache. Entries are written to a temporary beside their final name and renamed
(cosim.platform.tool_files.atomic_path): concurrent processes and killed builds never leave a partial FMU, and since the
builds are reproducible two processes racing for one key write the same bytes.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import stat
from pathlib import Path
from typing import Callable, Iterable

from cosim.fmus.source_trees import BUILDERS, FMU_SRC, PLANTS, SIGNALS_MODULE
from cosim.platform.tool_files import atomic_path, temporary_folder

SOURCE_TREES = (FMU_SRC, PLANTS, BUILDERS, SIGNALS_MODULE)
FORMAT = b"phd-cosim fmu cache 1\n"


def cache_root() -> Path | None:
    """The cache folder (not yet checked or created), or None when the cache is off."""
    chosen = os.environ.get("PHD_COSIM_CACHE_DIR")
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "phd-cosim"


def source_digest(trees: Iterable[Path] = SOURCE_TREES) -> hashlib._Hash:
    """sha256 over the names (relative to each tree's folder) and bytes of the .py/.c/.h files under `trees` (a
    tree may be one file)."""
    digest = hashlib.sha256(FORMAT)
    for tree in trees:
        paths = [tree] if tree.is_file() else tree.rglob("*")
        for path in sorted(p for p in paths if p.suffix in (".py", ".c", ".h") and p.is_file()):
            name = path.relative_to(tree.parent).as_posix().encode()
            data = path.read_bytes()
            digest.update(len(name).to_bytes(8, "little") + name + len(data).to_bytes(8, "little") + data)
    return digest


def tool_identity(compilers: dict[str, str]) -> bytes:
    """pythonfmu's version and each platform's compiler (resolved path, size, mtime), as key material."""
    import pythonfmu

    parts = [f"pythonfmu {getattr(pythonfmu, '__version__', '?')}"]
    for platform, command in sorted(compilers.items()):
        found = shutil.which(command)
        resolved = os.path.realpath(found) if found else ""
        info = os.stat(resolved) if resolved else None
        parts.append(f"{platform} {resolved} {info.st_size if info else 0} {info.st_mtime_ns if info else 0}")
    return "\n".join(parts).encode()


def _private_folder(path: Path) -> bool:
    """Whether path is a real folder of this user that no one else may write to."""
    try:
        info = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid() and not info.st_mode & 0o022


def _usable_folder(root: Path, key: str) -> Path | None:
    """root/key, created (0700) where missing, if it and root are private folders; else None."""
    folder = root / key
    try:
        for level in (root.parent, root, folder):
            if level is root.parent and level.exists():
                continue  # e.g. ~/.cache may be shared with other tools; our own folders are checked
            level.mkdir(mode=0o700, exist_ok=True)
    except OSError:
        return None
    return folder if _private_folder(root) and _private_folder(folder) else None


def cached_fmu(name: str, key_material: bytes, out_dir, build: Callable[[Path], Path]) -> Path:
    """out_dir/name: copied from the cache entry of key_material if there is one, else made by build(folder)
    (which writes `name` into the folder it is given) and stored in the cache for the next time."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    root = cache_root()
    key = hashlib.sha256(key_material).hexdigest()[:40]
    folder = _usable_folder(root, key) if root is not None else None
    if folder is None:
        return build(out)
    entry = folder / name
    try:
        info = os.lstat(entry)
        hit = stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid() and not info.st_mode & 0o022
    except OSError:
        hit = False
    if not hit:
        with temporary_folder("cache") as staging:
            built = build(Path(staging))
            with atomic_path(entry) as partial:
                shutil.copyfile(built, partial)
    target = out / name
    with atomic_path(target) as partial:
        shutil.copyfile(entry, partial)
    return target
