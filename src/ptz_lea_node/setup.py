import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'ptz_lea_node'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/examples', glob('config/examples/*.yaml')),
        ('share/' + package_name + '/doc', [f for f in glob('doc/*') if os.path.isfile(f)]),
        ('share/' + package_name + '/doc/exploratory', glob('doc/exploratory/*')),
    ],
    package_data={package_name: ['weights/*.pt']},
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='Local Executor Agent: detector backends, appearance features, the (action type, duration) policy (inference) and lea_node; its training and evaluation live in ptz_lab.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'lea_node = ptz_lea_node.lea_node:main',
            'lea_pool = ptz_lea_node.lea_pool_node:main',
        ],
    },
)
