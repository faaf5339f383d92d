from glob import glob

from setuptools import find_packages, setup

package_name = 'ptz_viz'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
        ('share/' + package_name + '/config', glob('config/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='Pictures of the system: camera mosaics and top-down maps of an episode (fast '
                'simulator or bag), the live RViz view and a Foxglove WebSocket server.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'viz_node = ptz_viz.viz_node:main',
            'episode_pictures = ptz_viz.animate:main',
            'foxglove_server = ptz_viz.foxglove_server:main',
            'health_node = ptz_viz.health_node:main',
        ],
    },
)
