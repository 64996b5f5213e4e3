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

PACKAGE = 'operator_controller'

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
    description=('Operator-based nonlinear controller (robust right coprime factorization, '
                 'Bezout identity: the paper\'s loop with A = 0, B = D^-1 and a 2-DOF '
                 'tracking controller; the paper\'s Fig. 6 sampled literally and two '
                 'baseline PIs for comparison) and its ROS 2 node.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller = operator_controller.controller_node:main',
            'grip_estimator = operator_controller.grip_estimator_node:main',
            'grasp = operator_controller.grasp_node:main',
        ],
    },
)
