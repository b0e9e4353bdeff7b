"""``package://<package>/<path>``: a file in a ROS package's share folder, as launch files and
parameters name them (the node's obstacles_file, the demo's configuration and scenario)."""
from __future__ import annotations

import sys
from pathlib import Path

from fibration_ros.ros.field_checks import InputError

PACKAGE_URI = "package://"


def _package_share(package: str) -> Path | None:
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package))
    except (LookupError, OSError, ValueError):
        # Outside a colcon workspace: a pip install puts setup.py's data_files in the prefix's
        # share/, and an editable install's source checkout is laid out like share/<package>.
        candidates = [Path(sys.prefix) / "share" / package]
        if package == "fibration_ros":
            candidates.append(Path(__file__).resolve().parents[2])
        return next((c for c in candidates if (c / "package.xml").is_file()), None)


def resolve_path(path: str) -> Path:
    """A file path, or ``package://<package>/<relative path>`` in the package's share folder.

    A package path stays inside that folder: ``..`` is refused before any file is looked at,
    and the resolved path (symlinks followed) must still lie inside, so a link cannot lead out,
    but for one place: a ``colcon build --symlink-install`` share folder links its files into
    the package's source tree (its package.xml among them), and a link resolving into that tree
    is the package's own file."""
    if not path.startswith(PACKAGE_URI):
        return Path(path).expanduser()
    package, _, relative = path[len(PACKAGE_URI):].partition("/")
    parts = Path(relative).parts
    if not package or not relative or Path(relative).is_absolute() or ".." in parts:
        raise InputError(f"cannot resolve {path}: a package path is package://<package>/"
                         "<path inside its share directory>, without '..'")
    share = _package_share(package)
    if share is None:
        raise InputError(f"cannot resolve {path}: package '{package}' is neither in the "
                         f"ament index (AMENT_PREFIX_PATH) nor installed under {sys.prefix}")
    root = share.resolve()
    file = (root / relative).resolve()
    if not any(file.is_relative_to(inside) for inside in _package_roots(share)):
        raise InputError(f"cannot resolve {path}: it leads out of {root} (a symbolic link)")
    return file


def _package_roots(share: Path) -> list[Path]:
    """Where a package's files may lie: its share folder, and the source tree that the share
    folder's package.xml links to (a --symlink-install workspace)."""
    roots = [share.resolve()]
    manifest = share / "package.xml"
    if manifest.is_symlink():
        roots.append(manifest.resolve().parent)
    return roots
