from glob import glob

from setuptools import find_packages, setup

package_name = "wbrd_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # The project's one config/ (robot facts, per-node parameters, scenarios), installed
        # once, here; every package reads it through wbrd_common.config.config_dir().
        ("share/" + package_name + "/config", glob("../../config/*.yaml") + glob("../../config/*.xml")),
        ("share/" + package_name + "/config/scenarios", glob("../../config/scenarios/*.yaml")),
        ("share/" + package_name + "/config/profiles", glob("../../config/profiles/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="WBRD developers",
    maintainer_email="wbrd@example.org",
    description="Interface contract, config loading and rclpy helpers shared by the WBRD packages",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
