# What a UAV radios to its teammates at step k (it publishes on /uavN/radio_out; the world
# delivers a copy on each teammate's /uavM/radio_in only when the channel model lets it
# through). A receiver finds gaps and duplicates by seq.
std_msgs/Header header      # stamp: simulated time of step k
uint16 sender               # UAV id
uint32 seq                  # per-sender sequence number, from 0, one per message
uint32 step                 # k
int32 cell_x                # sender's cell at step k, 1-based
int32 cell_y
int16 heading_deg           # sender's heading at step k, degrees
int32[] sensed_x            # cells the sender sensed since its previous message, 1-based
int32[] sensed_y            #   (same length as sensed_x)
int16[] sensed_target       # per sensed cell: the target found there, or Observation.NO_TARGET
int32 goal_x                # announced plan: the goal of the sender's last plan, 1-based
int32 goal_y                #   (0, 0: no plan announced yet)
int32[] plan_x              # announced plan: its planned cells after the current one, 1-based
int32[] plan_y
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
