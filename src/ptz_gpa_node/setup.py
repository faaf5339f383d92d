from glob import glob

from setuptools import find_packages, setup

package_name = 'ptz_gpa_node'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/examples', glob('config/examples/*.yaml')),
    ],
    # The trained weights (weights/*.pt) are installed with the package: gpa_node loads them,
    # scripts/gpa_train.sh and maddpg_train.sh copy ptz_lab's training runs there, and ptz_lab's
    # evaluate reads them.
    package_data={package_name: ['weights/*.pt']},
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='Global Planner Agent: target association, camera-target graph, GNN layers, the planner (inference) and gpa_node; its training and evaluation live in ptz_lab.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'gpa_node = ptz_gpa_node.gpa_node:main',
        ],
    },
)
