# The Python package swarm_teleop (python/swarm_teleop), installed by catkin (catkin_python_setup
# in CMakeLists.txt) beside the generated messages; not for pip.
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["swarm_teleop"], package_dir={"": "python"}))
