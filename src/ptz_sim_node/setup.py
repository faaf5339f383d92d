from glob import glob

from setuptools import find_packages, setup

package_name = 'ptz_sim_node'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='Simulator of PTZ cameras on poles, targets, occluders and a detector-confidence model: ROS-free world core, OpenCV renderer, scenario suites and sim_node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim_node = ptz_sim_node.sim_node:main',
        ],
    },
)
