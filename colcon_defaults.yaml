# colcon does not look inside a package's folder: mission_manager is the repository root and
# formation_msgs sits inside it, so name both base paths.
build:
  base-paths: [".", "formation_msgs"]
