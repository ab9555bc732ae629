# SPDX-License-Identifier: Apache-2.0
"""pip front end for the tf2_msgs CMake (rosidl) package.

The PyPI ROS wheels have no tf2_msgs, yet /tf and /tf_static need tf2_msgs/msg/TFMessage
(Foxglove, RViz and tf2 read only that type). `pip install --no-build-isolation --no-deps
src/tf2_msgs` runs the rosidl generators of the installed wheels (as src/safedrive_msgs
does), stages the result and packs it: the Python package into site-packages, libraries,
headers and share/ (ament index, .msg, type description) into the environment's prefix.
"""
import hashlib
import os
from pathlib import Path
import shutil
import subprocess
import sys
import sysconfig

from setuptools import setup

NAME = 'tf2_msgs'
HERE = Path(__file__).resolve().parent
BUILD = HERE / 'build' / 'cmake'
STAGE = HERE / 'build' / 'stage'
PREFIX = Path(sys.prefix)
PY_REL = Path(sysconfig.get_path('purelib', vars={'base': '.'})).as_posix().lstrip('./')
STAMP = STAGE / '.sources-sha256'


def cmake_build():
    """Configure, build and install the rosidl package into STAGE."""
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = str(PREFIX)   # the wheels' ament index
    env['PATH'] = f'{PREFIX / "bin"}{os.pathsep}{env.get("PATH", "")}'
    shutil.rmtree(BUILD, ignore_errors=True)
    shutil.rmtree(STAGE, ignore_errors=True)
    BUILD.mkdir(parents=True)
    generator = ['-G', 'Ninja'] if shutil.which('ninja') else []
    subprocess.run(
        ['cmake', *generator, str(HERE), f'-DCMAKE_PREFIX_PATH={PREFIX}',
         f'-DCMAKE_INSTALL_PREFIX={STAGE}', f'-DPython3_EXECUTABLE={sys.executable}',
         '-DBUILD_TESTING=OFF', '-DCMAKE_BUILD_TYPE=Release'],
        cwd=BUILD, env=env, check=True)
    subprocess.run(['cmake', '--build', '.', '--target', 'install', '--parallel', '2'],
                   cwd=BUILD, env=env, check=True)


def staged_data_files():
    """(install dir relative to prefix, [files]) for everything outside site-packages."""
    layout = {}
    for path in sorted(STAGE.rglob('*')):
        rel = path.relative_to(STAGE)
        if path.is_dir() or path == STAMP or rel.as_posix().startswith(PY_REL):
            continue
        layout.setdefault(rel.parent.as_posix(), []).append(str(path.relative_to(HERE)))
    return sorted(layout.items())


def sources_hash():
    files = [HERE / 'CMakeLists.txt', HERE / 'package.xml', *sorted(HERE.glob('msg/*.msg'))]
    digest = hashlib.sha256(sys.executable.encode())
    for path in files:
        digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()


# pip asks setup.py for metadata and then for a wheel; build once per source change.
if not STAMP.exists() or STAMP.read_text() != sources_hash():
    cmake_build()
    STAMP.write_text(sources_hash())

setup(
    name=NAME,
    version='0.36.0',
    description='tf2_msgs/msg/TFMessage (rosidl-generated), for environments without ROS',
    license='Apache-2.0',
    packages=[NAME, f'{NAME}.msg'],
    package_dir={'': (STAGE / PY_REL).relative_to(HERE).as_posix()},
    package_data={NAME: ['*.so'], f'{NAME}.msg': ['*.py']},
    data_files=staged_data_files(),
    zip_safe=False,
)
