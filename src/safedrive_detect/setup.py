# SPDX-License-Identifier: Apache-2.0
from glob import glob

from setuptools import setup

PACKAGE = 'safedrive_detect'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE],
    package_data={PACKAGE: ['class_maps/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='safedrive developers',
    maintainer_email='safedrive@example.org',
    description='YOLO road-user detector on onnxruntime',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'safedrive-detect = safedrive_detect.node:main',
            'safedrive-darknet2onnx = safedrive_detect.converter:main',
            'safedrive-detect-bench = safedrive_detect.benchmark:main',
            'safedrive-quantize = safedrive_detect.quantize:main',
            'safedrive-detect-accuracy = safedrive_detect.accuracy:main',
        ],
    },
)
