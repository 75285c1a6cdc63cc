from setuptools import find_packages, setup

package_name = 'soccer_vision'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # every parameter of each node with its default (--params-file)
        ('share/' + package_name + '/config',
         ['config/soccer_vision.yaml', 'config/soccer_camera_capture.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Soccer stack maintainers',
    maintainer_email='maintainers@soccer-stack.org',
    description=('Global vision of chapter 3: colour classification, run-length encoding, '
                 'blob analysis, robot identification.'),
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'soccer-vision = soccer_vision.node:main',
            'soccer-vision-calibrate = soccer_vision.calibrate:main',
        ],
    },
)
