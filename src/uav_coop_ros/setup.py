from setuptools import find_packages, setup

package_name = "uav_coop_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy", "foxglove-sdk"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    entry_points={
        "console_scripts": [
            "recorder = uav_coop_ros.recorder:main",
            "replay = uav_coop_ros.replay:main",
            "foxglove_bridge = uav_coop_ros.foxglove_bridge:main",
        ]
    },
    maintainer="uav_coop developers",
    maintainer_email="uav-coop@example.org",
    description="What the uav_coop nodes share (QoS profiles, simulated time stamps, quiet endpoints, main()) and the "
    "tools around a mission: the recorder, the replay and the Foxglove live view.",
    license="Apache-2.0",
)
