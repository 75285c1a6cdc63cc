from setuptools import find_packages, setup

package_name = 'soccer_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # every parameter of the node with its default (--params-file)
        ('share/' + package_name + '/config', ['config/soccer_planner.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Soccer stack maintainers',
    maintainer_email='maintainers@soccer-stack.org',
    description='Cellular-automaton path planner of chapter 4.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'soccer-planner = soccer_planner.node:main',
        ],
    },
)
