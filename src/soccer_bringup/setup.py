from setuptools import find_packages, setup

package_name = 'soccer_bringup'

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
    description='Whole-stack start-up: matches, the lockstep runner, tournaments, self-play.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'soccer-match = soccer_bringup.match:main',
            'soccer-tournament = soccer_bringup.tournament:main',
            'soccer-selfplay = soccer_bringup.selfplay:main',
            'soccer-goal-trace = soccer_bringup.goal_trace:main',
            'soccer-compare = soccer_bringup.compare:main',
            'soccer-stuck-trace = soccer_bringup.stuck_trace:main',
            'soccer-pool = soccer_bringup.pool:main',
        ],
    },
)
