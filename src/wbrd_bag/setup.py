from setuptools import find_packages, setup

package_name = "wbrd_bag"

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
    description="WBRD recording: MCAP recorder (rosbag2 layout), player, reports",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_recorder = wbrd_bag.recorder_node:main',
            'wbrd_player = wbrd_bag.player_node:main',
            'wbrd_report = wbrd_bag.report_cli:main',
            'wbrd_bag = wbrd_bag.bag_cli:main',
            'wbrd_foxglove = wbrd_bag.foxglove_node:main',
        ],
    },
)
