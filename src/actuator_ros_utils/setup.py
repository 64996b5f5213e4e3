from setuptools import find_packages, setup

PACKAGE = 'actuator_ros_utils'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='Actuator control team',
    maintainer_email='actuator-team@example.org',
    description='Shared ROS glue for the actuator nodes: parameter specs, QoS profiles.',
    license='Apache-2.0',
)
