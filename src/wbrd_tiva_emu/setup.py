from setuptools import find_packages, setup

package_name = "wbrd_tiva_emu"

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
    description="WBRD TM4C1294 emulator: the board firmware's ELF under Unicorn with a register model",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_tiva_emu = wbrd_tiva_emu.serve:main',
        ],
    },
)
