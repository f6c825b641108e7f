"""The four mission_manager nodes and the single-process bring-up (one executable each)."""
