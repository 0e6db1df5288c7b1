# UAV -> world at step k (topic /uavN/command): the control of seed 001 eq. 8 before
# saturation. The world applies it to step k only; a late command is counted, not applied.
std_msgs/Header header      # stamp: simulated time of step k
uint32 step                 # k: the step this command answers
uint16 uav_id
int16 wanted_heading_deg    # 0, 45, ..., 315; the world saturates the turn to +-135 deg
int32 goal_x                # the planned goal, 1-based (for inspection)
int32 goal_y
string behaviour            # merit function used: C, Cj, DS, DSj, ES, ...
uint8 phase                 # Observation.PHASE_*: which of the controls below applies
float64 turn_rad            # transit: heading change over step k, rad, counter-clockwise
                            #   positive; |turn_rad| <= speed / min_turn_radius, else saturated
uint32 plan_revision        # transit: the revision of the reference plan the UAV flies
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
