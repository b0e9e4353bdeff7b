from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'fibration_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=[PACKAGE, PACKAGE + '.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config',
         sorted(glob('config/*.yaml') + glob('config/*.urdf') + glob('config/*.pgm'))),
    ],
    # rclpy and the message packages are not listed: on a ROS system they come from the
    # distribution, in a plain venv from the ros-jazzy-* wheels (see .ci/requirements.txt).
    # numba compiles the search's collision checks (fibration_ros/clearance_kernel.py; wheels,
    # no compiler), the benchmark peer's collision predicate too; Pillow reads map_server maps' images
    install_requires=['setuptools', 'numpy', 'shapely', 'scipy', 'pyyaml', 'urdfdom-py', 'numba', 'pillow'],
    # matplotlib draws the demo's picture and the figures; OMPL only serves the benchmark peer
    extras_require={'demo': ['matplotlib'], 'plot': ['matplotlib'],
                    'bench': ['ompl==2.0.1', 'matplotlib'],
                    'test': ['pytest', 'hypothesis', 'ruckig']},
    zip_safe=True,
    maintainer='fibration_ros maintainers',
    maintainer_email='maintainers@fibration-ros.dev',
    description='Planar n-R arm planner with infeasibility certificates, as a ROS 2 node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fibration_node = fibration_ros.ros.main:main',
            'fibration-plan = fibration_ros.tools.cli:main',
            'fibration-demo = fibration_ros.tools.demo:main',
            'fibration-figures = fibration_ros.tools.plotting:main',
        ],
    },
)
