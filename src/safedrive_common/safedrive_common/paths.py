# SPDX-License-Identifier: Apache-2.0
"""Where installed and source-tree files of the safedrive packages live.

Three layouts are supported, looked up in this order:
- a colcon install (merged or isolated): the ament index of every prefix on
  AMENT_PREFIX_PATH (share/ament_index/resource_index/packages/<package>), files in
  <prefix>/share/<package>, executables in <prefix>/lib/<package>;
- a pip install into an environment: <sys.prefix>/share/<package>;
- an editable (pip -e) or colcon --symlink-install of a checkout: src/<package>/.
"""
import importlib.util
import os
from pathlib import Path
import sys

PACKAGE_INDEX = Path('share') / 'ament_index' / 'resource_index' / 'packages'


def ament_prefixes():
    """The install prefixes on AMENT_PREFIX_PATH, then this interpreter's prefix."""
    prefixes = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                if p]
    return prefixes + [Path(sys.prefix)]


def package_prefix(package):
    """The install prefix whose ament index has `package`, or None."""
    for prefix in ament_prefixes():
        if (prefix / PACKAGE_INDEX / package).is_file():
            return prefix
    return None


def package_share(package):
    """share/<package> of an installed package, else its folder in the source tree.

    Editable (pip -e) installs have no share/ copy: their files stay in src/<package>/.
    """
    prefix = package_prefix(package)
    for installed in ([prefix / 'share' / package] if prefix else []) + \
            [Path(sys.prefix) / 'share' / package]:
        if (installed / 'package.xml').is_file():
            return installed
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        source = Path(spec.origin).resolve().parents[1]
        if (source / 'package.xml').is_file():
            return source
    raise FileNotFoundError(f'package {package!r} not found in the ament index '
                            f'(AMENT_PREFIX_PATH), in {sys.prefix}/share nor as source')


def find_executable(name):
    """Path of console script `name`: next to this interpreter, in <prefix>/lib/<package>
    of an ament-indexed package (colcon's layout, as `ros2 run` finds it), or None."""
    local = Path(sys.executable).parent / name
    if local.is_file():
        return local
    for prefix in ament_prefixes():
        index = prefix / PACKAGE_INDEX
        if not index.is_dir():
            continue
        for marker in sorted(index.iterdir()):
            candidate = prefix / 'lib' / marker.name / name
            if candidate.is_file() and os.access(candidate, os.X_OK):
                return candidate
    return None


def repo_root():
    """The safedrive checkout (for .cache/ and out/), when running from one."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / '.git').exists() and (parent / 'src' / 'safedrive_common').is_dir():
            return parent
    return None


def user_cache_home():
    """$XDG_CACHE_HOME/safedrive, or ~/.cache/safedrive (XDG base directory default)."""
    base = os.environ.get('XDG_CACHE_HOME') or str(Path.home() / '.cache')
    return Path(base) / 'safedrive'


def cache_dir(*parts):
    """A writable cache folder: $SAFEDRIVE_CACHE_DIR if set, else <checkout>/.cache
    (git-ignored) when running from a source checkout, else the user's XDG cache.

    Never inside an install tree (install/<package>/lib/... may be read-only or shared).
    """
    configured = os.environ.get('SAFEDRIVE_CACHE_DIR')
    root = repo_root()
    if configured:
        base = Path(configured)
    elif root is not None:
        base = root / '.cache'
    else:
        base = user_cache_home()
    folder = base.joinpath(*parts)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def kitti_root():
    """The KITTI data folder: $SAFEDRIVE_KITTI_DIR, else ../shared/kitti beside the checkout.

    Raises FileNotFoundError naming both when neither exists.
    """
    configured = os.environ.get('SAFEDRIVE_KITTI_DIR')
    root = repo_root()
    folder = Path(configured) if configured else (
        (root.parent / 'shared' / 'kitti') if root is not None else None)
    if folder is None or not folder.is_dir():
        raise FileNotFoundError(
            f'KITTI data not found at {folder} (set SAFEDRIVE_KITTI_DIR, or put it at '
            f'../shared/kitti beside the safedrive checkout)')
    return folder.resolve()
