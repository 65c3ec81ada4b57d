"""The Livox MID-360 lidar through its SDK2 UDP protocol, in Python (no Livox SDK needed)."""
