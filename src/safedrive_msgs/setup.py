# SPDX-License-Identifier: Apache-2.0
"""pip front end for the safedrive_msgs CMake (rosidl) package.

`pip install --no-build-isolation src/safedrive_msgs` runs the rosidl generators of the
ROS 2 Jazzy wheels already installed in the target environment, installs the result into
a staging prefix and packs it: the Python package into site-packages, the C/C++ libraries,
headers and share/ files (ament index, .msg, CMake config) into the environment's prefix,
where the wheels keep theirs. Colcon users build the same CMakeLists.txt as usual.
"""
import hashlib
import os
from pathlib import Path
import shutil
import subprocess
import sys
import sysconfig

from setuptools import setup

HERE = Path(__file__).resolve().parent
BUILD = HERE / 'build' / 'cmake'
STAGE = HERE / 'build' / 'stage'
PREFIX = Path(sys.prefix)
PY_REL = Path(sysconfig.get_path('purelib', vars={'base': '.'})).as_posix().lstrip('./')


def cmake_build():
    """Configure, build and install the rosidl package into STAGE."""
    env = dict(os.environ)
    # The ament index of the wheels lives in the environment prefix.
    env['AMENT_PREFIX_PATH'] = str(PREFIX)
    env['PATH'] = f'{PREFIX / "bin"}{os.pathsep}{env.get("PATH", "")}'
    shutil.rmtree(BUILD, ignore_errors=True)
    shutil.rmtree(STAGE, ignore_errors=True)
    BUILD.mkdir(parents=True)
    generator = ['-G', 'Ninja'] if shutil.which('ninja') else []
    subprocess.run(
        ['cmake', *generator, str(HERE),
         f'-DCMAKE_PREFIX_PATH={PREFIX}', f'-DCMAKE_INSTALL_PREFIX={STAGE}',
         f'-DPython3_EXECUTABLE={sys.executable}', '-DBUILD_TESTING=OFF',
         '-DCMAKE_BUILD_TYPE=Release'],
        cwd=BUILD, env=env, check=True)
    subprocess.run(['cmake', '--build', '.', '--target', 'install', '--parallel', '2'],
                   cwd=BUILD, env=env, check=True)


def staged_data_files():
    """(install dir relative to prefix, [files]) for everything outside site-packages."""
    layout = {}
    for path in sorted(STAGE.rglob('*')):
        rel = path.relative_to(STAGE)
        if path.is_dir() or path == stamp or rel.as_posix().startswith(PY_REL):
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
stamp = STAGE / '.sources-sha256'
if not stamp.exists() or stamp.read_text() != sources_hash():
    cmake_build()
    stamp.write_text(sources_hash())

site_dir = (STAGE / PY_REL).relative_to(HERE).as_posix()
setup(
    name='safedrive_msgs',
    version='0.1.0',
    description='safedrive interface definitions (rosidl-generated Python package)',
    license='Apache-2.0',
    packages=['safedrive_msgs', 'safedrive_msgs.msg'],
    package_dir={'': site_dir},
    package_data={'safedrive_msgs': ['*.so'], 'safedrive_msgs.msg': ['*.py']},
    data_files=staged_data_files(),
    zip_safe=False,
)
