from setuptools import find_packages, setup

package_name = "uav_agent"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="uav_coop developers",
    maintainer_email="uav-coop@example.org",
    description="The uav_coop UAV node: one process per UAV, its own belief, planner and radio.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "agent_node = uav_agent.agent_node:main",
            "agents_node = uav_agent.agents_node:main_many",  # several UAV nodes in one process
        ]
    },
)
