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
            'robust_stability = actuator_bringup.robust_stability:main',
            'controller_report = actuator_bringup.controller_report:main',
        ],
    },
)
