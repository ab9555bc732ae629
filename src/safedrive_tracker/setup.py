# SPDX-License-Identifier: Apache-2.0
from glob import glob

from setuptools import setup

PACKAGE = 'safedrive_tracker'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy'],
    # colcon test runs pytest only for packages that declare it (else unittest: 0 tests).
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='safedrive developers',
    maintainer_email='safedrive@example.org',
    description='Multi-object tracker on the ground plane with velocities',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'safedrive-tracker = safedrive_tracker.node:main',
            'safedrive-bench-tracker = safedrive_tracker.benchmark:main',
        ],
    },
)
