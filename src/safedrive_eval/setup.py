# SPDX-License-Identifier: Apache-2.0
from setuptools import setup

PACKAGE = 'safedrive_eval'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE] + [f'{PACKAGE}.{stage}'
                          for stage in ('danger', 'egomotion', 'ranging', 'tracker')],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
    ],
    install_requires=['setuptools'],
    # colcon test runs pytest only for packages that declare it (else unittest: 0 tests).
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='safedrive developers',
    maintainer_email='safedrive@example.org',
    description='Evaluation and replay tools that chain several safedrive stages',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'safedrive-danger-scenarios = safedrive_eval.danger.report:main',
            'safedrive-eval-egomotion = safedrive_eval.egomotion.eval_tool:main',
            'safedrive-eval-ranging = safedrive_eval.ranging.eval_tool:main',
            'safedrive-eval-tracker = safedrive_eval.tracker.report:main',
            'safedrive-eval-tracker-noise = safedrive_eval.tracker.noise_check:main',
        ],
    },
)
