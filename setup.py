"""ament_python package definition of mission_manager (executables land in lib/mission_manager)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "mission_manager"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mission_manager maintainers",
    maintainer_email="maintainers@mission-manager.dev",
    description="Formation coverage mission manager for camera quadcopters (ROS 2 Jazzy).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mission-plan = mission_manager.cli:main",
            "coverage_planner = mission_manager.nodes.entry:coverage_planner",
            "trajectory_optimiser = mission_manager.nodes.entry:trajectory_optimiser",
            "distance_computer = mission_manager.nodes.entry:distance_computer",
            "mode_supervisor = mission_manager.nodes.entry:mode_supervisor",
            "bringup = mission_manager.nodes.entry:bringup",
            "fleet_simulator = mission_manager.nodes.entry:fleet_simulator",
            "coverage_monitor = mission_manager.nodes.entry:coverage_monitor",
            "mavlink_bridge = mission_manager.nodes.entry:mavlink_bridge",
            "mission-demo = mission_manager.demo.run:main",
        ],
    },
)
