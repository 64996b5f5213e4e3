# Copyright 2026 The actuator project authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'actuator_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='Actuator control team',
    maintainer_email='actuator-team@example.org',
    description='Experiments end to end: scenarios, Fast DDS profile, metrics and plots '
                'from the bags (bag tools: actuator_bags).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'experiment = actuator_bringup.experiment:main',
            'estimator_controller = actuator_bringup.estimator_controller:main',
            'analyse = actuator_bringup.analyse:main',
            'bench_video = actuator_bringup.bench:main',
        ],
    },
)
