from setuptools import find_packages, setup

package_name = 'ptz_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='MCAP rosbag2 recorder and player on rosbags: typestore, bag writer/reader, '
                'record and play.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'record = ptz_bag.record_node:main',
            'play = ptz_bag.play_node:main',
        ],
    },
)
