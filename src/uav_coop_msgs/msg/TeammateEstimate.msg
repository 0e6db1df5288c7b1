# One UAV's view of one teammate or of the ground station's link (topic /uavN/teammates,
# one message per teammate and one for the station's link, if any, every
# publish_every steps): when it last heard from it, what its update-time predictor expects
# next (seed 000 eq. 16), and where it plans the teammate now (the last received state,
# naive, or the OLFO prediction). Cells 1-based.
std_msgs/Header header          # stamp: simulated time of the observer's step
uint16 observer                 # this UAV
uint16 teammate                 # its UAV id; the team size N: the ground station's link
string policy                   # naive | olfo; ground: the ground station's link
int32 last_update_step          # step at which news last arrived (-1: never)
int32 last_report_step          # sent step of the newest report received (-1: none)
uint8 predicted_state           # eq. 16's j*: 0-based fuzzy interval state
float64 predicted_interval      # its worst case l_j*, steps after the last update
uint8 markov_order              # chain order in use (chosen by BIC unless fixed)
float64[] state_probabilities   # estimated probability of each next interval state
int32 cell_x                    # where the observer plans the teammate now
int32 cell_y
int16 heading_deg               # 0, 45, ..., 315
uint32 received                 # reports received from it
uint32 gaps                     # sequence numbers missing so far
uint32 duplicates
uint32 reordered                # received after a newer one
