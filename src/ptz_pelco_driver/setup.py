from glob import glob

from setuptools import find_packages, setup

package_name = 'ptz_pelco_driver'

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
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='Hardware drivers: Pelco-D codec and serial transport, device emulator, ONVIF PTZ backend, pelco_driver_node and onvif_driver_node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'pelco_driver_node = ptz_pelco_driver.pelco_driver_node:main',
            'pelco_emulator = ptz_pelco_driver.pelco_emulator:main',
            'onvif_driver_node = ptz_pelco_driver.onvif_driver_node:main',
            'onvif_emulator = ptz_pelco_driver.onvif_emulator:main',
            'onvif_speed = ptz_pelco_driver.onvif_speed:main',
        ],
    },
)
