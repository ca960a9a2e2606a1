"""The suite's node executables. Each converts messages, holds state and publishes; the physics
is in the reentry_gms core."""
