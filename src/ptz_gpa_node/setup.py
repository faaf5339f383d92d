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
    ],
    # The trained weights (weights/*.pt) and the evaluation's suite files are installed with
    # the package.
    package_data={package_name: ['weights/*.pt', 'suites/*.yaml.gz']},
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='Global Planner Agent: target association, camera-target graph, GNN layers, DQN training, evaluation and gpa_node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'train_gpa = ptz_gpa_node.train:main',
            'train_maddpg = ptz_gpa_node.train_maddpg:main',
            'gpa_node = ptz_gpa_node.gpa_node:main',
            'evaluate = ptz_gpa_node.evaluate:main',
        ],
    },
)
