from glob import glob

from setuptools import find_packages, setup

package_name = 'soccer_console'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    package_data={package_name: ['static/*', 'foxglove_layout.json']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/static', glob('soccer_console/static/*')),
        ('share/' + package_name, ['soccer_console/foxglove_layout.json']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Soccer stack maintainers',
    maintainer_email='maintainers@soccer-stack.org',
    description='A live console in the browser: watch, understand and stop a match.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'soccer-console = soccer_console.node:main',
        ],
    },
)
