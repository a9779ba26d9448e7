from setuptools import find_packages, setup

package_name = "wbrd_sim"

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
    description="WBRD pybullet twin: plant, pumps, contact sensing, DC motors, marker camera, lock-step sim node",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_sim = wbrd_sim.sim_node:main',
        ],
    },
)
