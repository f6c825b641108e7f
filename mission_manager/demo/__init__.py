"""The main job: fly a scenario in simulation over DDS and report it like the paper's section V."""
