from setuptools import find_packages, setup

package_name = "wbrd_vision"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="WBRD developers",
    maintainer_email="wbrd@example.org",
    description="WBRD camera node: marker-centroid joint angles (paper Algorithm 1 done right)",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_camera = wbrd_vision.camera_node:main',
            'wbrd_angles = wbrd_vision.angles_cli:main',
            'wbrd_calibrate = wbrd_vision.calibrate_cli:main',
        ],
    },
)
