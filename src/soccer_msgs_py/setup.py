from setuptools import find_packages, setup

package_name = 'soccer_msgs_py'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    package_data={'soccer_msgs_py': ['data/*']},
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Soccer stack maintainers',
    maintainer_email='maintainers@soccer-stack.org',
    description=('Shared layer of the soccer stack: geometry, constants, domain types, message '
                 'conversions, QoS, the RF protocol, the CDR codec, the node runner.'),
    license='Apache-2.0',
    python_requires='>=3.10',
)
