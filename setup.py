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
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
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
            "coverage_planner = mission_manager.nodes.coverage_planner:main",
            "trajectory_optimiser = mission_manager.nodes.trajectory_optimiser:main",
            "distance_computer = mission_manager.nodes.distance_computer:main",
            "mode_supervisor = mission_manager.nodes.mode_supervisor:main",
            "bringup = mission_manager.nodes.bringup:main",
            "fleet_simulator = mission_manager.nodes.fleet_simulator:main",
            "coverage_monitor = mission_manager.nodes.coverage_monitor:main",
            "mavlink_bridge = mission_manager.nodes.mavlink_bridge:main",
            "mission-demo = mission_manager.demo.run:main",
        ],
    },
)
