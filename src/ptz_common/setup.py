from setuptools import find_packages, setup

package_name = 'ptz_common'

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
    description='ROS-free shared core of PTZ-HRL: commands, head state and kinematics, optics, '
                'pinhole camera model, angles, detections, assignments; ros/ message converters.',
    license='Apache-2.0',
)
