# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Packaging of the mvbayes_ros ament_python package."""
from glob import glob
import os

from setuptools import find_packages, setup

PACKAGE_NAME = 'mvbayes_ros'
# Shipped non-Python files inside the Python package (model weights, bundled data, bags).
PACKAGE_DATA_SUFFIXES = (
    '.pt', '.pth', '.onnx', '.gz', '.json', '.npz', '.npy', '.mcap', '.db3', '.yaml', '.txt',
)


def shipped_package_files():
    """List the data files under the package directory, relative to it, for package_data."""
    package_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), PACKAGE_NAME)
    shipped = []
    for directory, subdirectories, filenames in os.walk(package_dir):
        subdirectories[:] = [d for d in subdirectories if d != '__pycache__']
        for filename in filenames:
            if filename.endswith(PACKAGE_DATA_SUFFIXES):
                shipped.append(
                    os.path.relpath(os.path.join(directory, filename), package_dir))
    return sorted(shipped)


def bundled_data_files():
    """Install the repository's top-level data/ (Shelf, format samples) to share/<pkg>/data.

    The data lives beside the packages so that both the source checkout and an installed copy
    find it (`mvbayes_ros.data.paths`); it is installed only when building from a checkout.
    """
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.join(here, '..', 'data')
    entries = []
    for directory, subdirectories, filenames in os.walk(root):
        subdirectories.sort()
        files = sorted(os.path.relpath(os.path.join(directory, f), here) for f in filenames)
        if files:
            target = os.path.join('share', PACKAGE_NAME, 'data', os.path.relpath(directory, root))
            entries.append((os.path.normpath(target), files))
    return entries


setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE_NAME: shipped_package_files()},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
        ('share/' + PACKAGE_NAME + '/config',
         sorted(glob('config/*.yaml') + glob('config/*.xml'))),
        ('share/' + PACKAGE_NAME + '/launch', sorted(glob('launch/*.launch.py'))),
        ('share/' + PACKAGE_NAME + '/rviz', sorted(glob('rviz/*.rviz'))),
        ('share/' + PACKAGE_NAME, ['LICENSE']),
    ] + bundled_data_files(),
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='mvbayes_ros maintainers',
    maintainer_email='maintainer@mvbayes-ros.example.org',
    description='Multi-camera multi-person 3D pose tracking by recursive Bayesian filtering.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'tracker = mvbayes_ros.ros.startup:tracker_main',
            'replay = mvbayes_ros.ros.replay:main',
            'record = mvbayes_ros.ros.exporter:main',
            'shelf_benchmark = mvbayes_ros.tools.shelf_benchmark:main',
            'speed_benchmark = mvbayes_ros.tools.speed_benchmark:main',
            'evaluate_models = mvbayes_ros.tools.evaluate_models:main',
            'train_models = mvbayes_ros.models.train:main',
            'convert_dataset = mvbayes_ros.tools.convert_dataset:main',
            'tracking_benchmark = mvbayes_ros.tools.tracking_benchmark:main',
            'part_network_benchmark = mvbayes_ros.tools.part_network_benchmark:main',
            'part_fields = mvbayes_ros.ros.startup:part_fields_main',
            'part_fields_bandwidth = mvbayes_ros.tools.part_fields_bandwidth:main',
            'soak_benchmark = mvbayes_ros.tools.soak_benchmark:main',
            'detection_statistics = mvbayes_ros.tools.detection_statistics:main',
            'studio_benchmark = mvbayes_ros.tools.studio_benchmark:main',
            'mechanism_budget = mvbayes_ros.tools.mechanism_budget:main',
        ],
    },
)
