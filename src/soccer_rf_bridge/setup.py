from setuptools import find_packages, setup

package_name = 'soccer_rf_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/soccer_rf_bridge.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Soccer stack maintainers',
    maintainer_email='maintainers@soccer-stack.org',
    description='The 2400-baud RF link: way/power commands out as UUU frames over pyserial.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'soccer-rf-bridge = soccer_rf_bridge.node:main',
        ],
    },
)
