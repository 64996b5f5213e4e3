from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'angle_estimator'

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
    description='Bending angle of the actuator from camera images (red tip marker, blue root marker).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'estimator = angle_estimator.estimator_node:main',
            'calibrate = angle_estimator.calibrate:main',
            'estimate_bag = angle_estimator.estimate_bag:main',
        ],
    },
)
