# World -> one UAV, once per lock-step step k (topic /uavN/observation): the UAV's own pose
# after the world integrated the kinematics, and its sensor reading there (seed 001 eq. 4).
# Cells are in the paper's 1-based grid coordinates.
std_msgs/Header header      # stamp: simulated time of step k; frame_id: "map"
uint32 step                 # k
uint16 uav_id
int32 cell_x                # cell, 1..width
int32 cell_y                # cell, 1..height
int16 heading_deg           # 0, 45, ..., 315, counter-clockwise from +x
int16 found_target          # id of the target standing on this cell, or NO_TARGET
int16 NO_TARGET = -1
bool mission_over           # true: all targets found or k_max reached; no command expected
