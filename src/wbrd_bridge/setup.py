from setuptools import find_packages, setup

package_name = "wbrd_bridge"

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
    description="WBRD bridge: RS-232 protocol to the TI TIVA TM4C1294 board (PWM + direction, vacuum pumps)",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_bridge = wbrd_bridge.bridge_node:main',
            'wbrd_board_emulator = wbrd_bridge.board_emulator:main',
            'wbrd_bringup = wbrd_bridge.bringup_node:main',
            'wbrd_board_check = wbrd_bridge.board_check_cli:main',
        ],
    },
)
