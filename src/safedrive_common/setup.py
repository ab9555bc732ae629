# SPDX-License-Identifier: Apache-2.0
from setuptools import setup

PACKAGE = 'safedrive_common'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE],
    package_data={PACKAGE: ['fastdds.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
    ],
    install_requires=['setuptools', 'numpy'],
    # colcon test runs pytest only for packages that declare it (else unittest: 0 tests).
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='safedrive developers',
    maintainer_email='safedrive@example.org',
    description='Shared code of the safedrive graph',
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
