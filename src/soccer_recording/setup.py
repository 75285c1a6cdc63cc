from setuptools import find_packages, setup

package_name = 'soccer_recording'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Soccer stack maintainers',
    maintainer_email='maintainers@soccer-stack.org',
    description='Recording of every topic to MCAP, replay, video rendering, regression checks.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'soccer-record = soccer_recording.record:main',
            'soccer-replay = soccer_recording.replay:main',
            'soccer-render = soccer_recording.video:main',
        ],
    },
)
