"""The rig: one owner thread for the robot (or twin) and its sensors."""
