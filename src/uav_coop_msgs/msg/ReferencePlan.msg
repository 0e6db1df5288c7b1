# The ground station's reference paths for the transit phase (seed 000 eq. 1): the
# Pareto-optimal plan for the scenario's coefficients λ_j, published at start-up and again
# after every replan (topic /ground/reference_plan, latched: a late joiner gets the
# current plan). Each UAV's path is also on /uavN/reference_path.
std_msgs/Header header      # stamp: simulated time of the step the plan starts from
uint32 revision             # 0: the offline plan; n: the n-th replan
float64[] lambdas           # λ_j per UAV, each in (0, 1)
float64[] objectives        # J_j per UAV: risk exposure + w_len length + w_sep separation
float64[] survival          # planned survival probability per UAV: exp(-risk exposure)
float64 potential           # Σ_j λ_j J_j
nav_msgs/Path[] paths       # per UAV: its reference path through cell centres (1 cell = 1 m)
Threat[] threats            # the pop-up threats the plan avoids (none in revision 0)
uint32 planned_step         # the transit step at which it was planned (0: before take-off)
float64 planning_ms         # wall time the planner took, ms (the replan latency)
uint16[] uav_ids            # the UAV of each path, λ, J and survival above (a replan leaves out
                            #   the UAVs that have arrived)
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
