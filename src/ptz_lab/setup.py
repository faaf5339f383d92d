from setuptools import find_packages, setup

package_name = 'ptz_lab'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    # The evaluation's shipped suite files. The trained weights stay with the packages that load
    # them (ptz_lea_node/weights, ptz_gpa_node/weights).
    package_data={package_name: ['suites/*.yaml.gz', 'suites/*.json']},
    include_package_data=True,
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='PTZ-HRL developers',
    maintainer_email='dev@ptz-hrl.invalid',
    description='ROS-free research lab: Gymnasium and option-level envs, the LEA-on-World '
                'scheduler, LEA and GPA trainers, MADDPG, baselines, oracle, metrics, evaluate and '
                'eval_lea.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'train_lea = ptz_lab.train_lea:main',
            'train_lea_pdqn = ptz_lab.train_lea_pdqn:main',
            'train_lea_dqfd = ptz_lab.train_lea_dqfd:main',
            'train_lea_mpdqn = ptz_lab.train_lea_mpdqn:main',
            'eval_lea = ptz_lab.eval_lea:main',
            'train_gpa = ptz_lab.train_gpa:main',
            'train_gpa_imitation = ptz_lab.train_gpa_imitation:main',
            'train_gpa_finetune = ptz_lab.train_gpa_finetune:main',
            'train_maddpg = ptz_lab.train_maddpg:main',
            'evaluate = ptz_lab.evaluate:main',
        ],
    },
)
