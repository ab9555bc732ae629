# SPDX-License-Identifier: Apache-2.0
from glob import glob

from setuptools import setup

PACKAGE = 'safedrive_danger'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    # colcon test runs pytest only for packages that declare it (else unittest: 0 tests).
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='safedrive developers',
    maintainer_email='safedrive@example.org',
    description='Danger evaluation D in [0, 10] per tracked object and haptic level',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'safedrive-danger = safedrive_danger.node:main',
        ],
    },
)
