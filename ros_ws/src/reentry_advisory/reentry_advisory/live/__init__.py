"""Live viewing of a run (Rerun web viewer, Foxglove), no ROS import."""
