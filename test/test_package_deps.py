# SPDX-License-Identifier: Apache-2.0
"""Every package declares what it imports: the imports of its modules (an ast walk, lazy
imports inside functions included) against the depend / exec_depend (and, for its tests,
test_depend) entries of its package.xml, through rosdep keys.

An import is a ROS package of the same name (rclpy, sensor_msgs, ...) unless IMPORT_KEYS
maps it: a rosdep key (python3-numpy) or, where rosdep has none, the PyPI name.
"""
import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ElementTree

import pytest

SRC = Path(__file__).resolve().parents[1] / 'src'
IMPORT_KEYS = {
    'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'cv2': 'python3-opencv',
    'scipy': 'python3-scipy', 'matplotlib': 'python3-matplotlib', 'tqdm': 'python3-tqdm',
    'serial': 'python3-serial', 'av': 'python3-av', 'pytest': 'python3-pytest',
    # No rosdep keys: the PyPI names (requirements.txt pins them).
    'rosbags': 'rosbags', 'onnx': 'onnx', 'onnxruntime': 'onnxruntime',
    'motmetrics': 'motmetrics', 'mcap': 'mcap', 'mcap_ros2': 'mcap-ros2-support',
}
# Test helpers that live among a package's modules: their imports are test dependencies.
TEST_SUPPORT = {('safedrive_common', 'testing.py')}
# Imports a package.xml cannot declare without a dependency cycle, each with its reason.
# An entry that no longer matches an import fails the test (so it is removed).
ALLOWED_UNDECLARED = {}
# safedrive dependencies used without an import (executables started, files read), with why.
RUNTIME_ONLY = {
    'safedrive_common': {'safedrive_msgs'},      # bag_types reads its .msg files
    'safedrive_bag_tools': {'safedrive_msgs'},   # player / recorder decode its types
    'safedrive_bringup': {'safedrive_msgs'},     # the recording's types (report, recording)
}
PENDING = {}   # package -> reason, for an undeclared import being worked on (strict xfail)
PACKAGES = [pytest.param(p, marks=[pytest.mark.xfail(strict=True, reason=PENDING[p])]
                         if p in PENDING else [], id=p)
            for p in sorted(p.parent.name for p in SRC.glob('*/package.xml')
                            if (p.parent / 'setup.py').is_file()
                            and 'ament_python' in p.read_text())]


def imports_of(path):
    """Top-level module names that `path` imports (absolute imports only)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split('.')[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names)


def package_imports(package):
    """({import: [files]} of the package's modules, the same of its tests)."""
    run, test = {}, {}
    root = SRC / package
    for path in sorted(root.rglob('*.py')):
        relative = path.relative_to(root)
        if relative.parts[0] in ('build', 'setup.py') or relative.name == 'setup.py':
            continue
        is_test = relative.parts[0] == 'test' or relative.name == 'conftest.py' or \
            (package, relative.name) in TEST_SUPPORT
        for name in imports_of(path) - {package}:
            (test if is_test else run).setdefault(name, []).append(str(relative))
    return run, test


def declared(package):
    """({run keys}, {test keys}) of package.xml."""
    root = ElementTree.parse(SRC / package / 'package.xml').getroot()
    keys = {tag: {e.text.strip() for e in root.findall(tag)}
            for tag in ('depend', 'exec_depend', 'test_depend', 'build_depend')}
    run = keys['depend'] | keys['exec_depend']
    return run, run | keys['test_depend']


def key(name):
    return IMPORT_KEYS.get(name, name)


@pytest.mark.parametrize('package', PACKAGES)
def test_every_import_is_declared_in_package_xml(package):
    run_imports, test_imports = package_imports(package)
    run_keys, test_keys = declared(package)
    missing = []
    for imports, keys, tag in ((run_imports, run_keys, 'exec_depend'),
                               (test_imports, test_keys, 'test_depend')):
        for name, files in sorted(imports.items()):
            if key(name) not in keys and (package, name) not in ALLOWED_UNDECLARED:
                missing.append(f'<{tag}>{key(name)}</{tag}>  (import {name}: {files[0]})')
    assert not missing, f'{package}/package.xml lacks:\n  ' + '\n  '.join(missing)


@pytest.mark.parametrize('package', PACKAGES)
def test_no_unused_safedrive_dependency(package):
    """A node package pulls in only the safedrive packages it imports: deploying the danger
    node must not bring the detector stack (tools that chain stages live in safedrive_eval)."""
    run_imports, _ = package_imports(package)
    run_keys, _ = declared(package)
    unused = sorted(k for k in run_keys
                    if k.startswith('safedrive_') and k not in run_imports
                    and k not in RUNTIME_ONLY.get(package, ()))
    assert not unused, f'{package}/package.xml exec-depends on {unused} but never imports them'


def test_allowed_exceptions_are_still_real_imports():
    for (package, name), reason in ALLOWED_UNDECLARED.items():
        run_imports, _ = package_imports(package)
        assert name in run_imports, f'{package} no longer imports {name}: remove the entry'
        assert reason


def test_the_walk_finds_lazy_imports(tmp_path):
    path = tmp_path / 'm.py'
    path.write_text('import os\nfrom numpy import array\n\n\ndef f():\n    import yaml.x\n'
                    '    from . import sibling\n')
    assert imports_of(path) == {'numpy', 'yaml'}
