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
uint8 phase                 # PHASE_SEARCH: the grid fields above; PHASE_TRANSIT: the fields below
uint8 PHASE_SEARCH = 0
uint8 PHASE_TRANSIT = 1
uint8 PHASE_JOIN = 2        # before the mission: the world's probe, answered by a Command of this phase
# Transit phase (a Dubins car, seed 000 §4): the pose at the start of step k, continuous.
# (cell_x, cell_y, heading_deg above: the nearest cell and 45-degree heading, for display.)
float64 x                   # cells, 1-based
float64 y
float64 heading_rad         # counter-clockwise from +x
bool arrived                # within the arrival radius of its goal: it flies no more
Threat[<=1] threat          # the pop-up threat, when the UAV's sensor detects it at this pose
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
