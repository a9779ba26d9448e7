from setuptools import find_packages, setup

package_name = "wbrd_lab"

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
    description="WBRD lab: the controller loop driven offline (in-process runner, re-drive, Monte Carlo, tuning)",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_inprocess = wbrd_lab.inprocess_cli:main',
            'wbrd_tune = wbrd_lab.tune_cli:main',
            'wbrd_redrive = wbrd_lab.redrive_cli:main',
        ],
    },
)
