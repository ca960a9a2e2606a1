"""Thin rclpy nodes of the reentry advisory suite over the reentry_gms core library."""
