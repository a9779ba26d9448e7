from setuptools import find_packages, setup

package_name = "wbrd_operator"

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
    description="WBRD operator console: status, watch, arm, start, stop, e-stop, reset and parameters of a running graph",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'wbrd_ctl = wbrd_operator.ctl_node:main',
        ],
    },
)
