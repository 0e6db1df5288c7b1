from setuptools import find_packages, setup

package_name = "uav_coop"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(),
    package_data={"uav_coop.scenarios": ["*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    python_requires=">=3.11",
    install_requires=[
        "numpy",
        "scipy",
        "pyyaml",
        "matplotlib",
        "filterpy",
        "mcap",
        "mcap-ros2-support",
        "numba",
        "dask",
        "distributed",
    ],
    extras_require={"test": ["pytest", "hypothesis", "mypy", "ruff"]},
    zip_safe=True,
    maintainer="uav_coop developers",
    maintainer_email="uav-coop@example.org",
    description="ROS-free core of uav_coop: cooperative multi-UAV search and Monte Carlo studies.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["uavcoop = uav_coop.cli:main"]},
)
