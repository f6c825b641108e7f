"""mission_manager: plans and supervises area surveillance and inspection by a camera formation."""
