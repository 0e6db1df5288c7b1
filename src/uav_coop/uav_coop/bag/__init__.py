"""Mission recordings: rosbag2 (MCAP) bags written and read without ROS (issue 15).

``rosbag2`` writes and reads the bag folders, ``msgdefs`` finds the message definitions
they carry, ``record`` makes the in-process recording of a mission and ``mission`` loads a
bag back into the objects of ``results.json``.
"""
