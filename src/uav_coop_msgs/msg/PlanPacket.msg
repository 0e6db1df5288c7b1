# The ground station's current plan as it radios it in the transit phase (inside its
# GroundReport): the paths as cell lists rather than nav_msgs/Path, so that the radio packet
# stays small (about a tenth of the size: the bandwidth models charge it). The same plan
# for viewers, with its objectives, is the latched ReferencePlan of the same revision.
uint32 revision             # n: the n-th replan
uint32 planned_step         # the transit step at which it was planned
float64 planning_ms         # wall time the replan took, ms
uint16[] uav_ids            # the UAV of each path (the UAVs still flying when it was planned)
uint32[] path_ends          # path k is cells path_ends[k-1] (0 for k = 0) .. path_ends[k] - 1
int32[] cells_x             # the paths' cells, 1-based, from the cell the station last heard
int32[] cells_y             #   the UAV in to its goal
Threat[] threats            # the pop-up threats the plan avoids
