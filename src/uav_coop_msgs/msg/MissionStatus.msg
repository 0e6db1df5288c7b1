# Mission progress, published by the world once per step (topic /mission_status, latched).
std_msgs/Header header      # stamp: simulated time of step k
string scenario
uint32 step                 # k
uint32 k_max
uint8 state                 # STATE_RUNNING, STATE_DONE
uint8 STATE_RUNNING = 0
uint8 STATE_DONE = 1
uint16 targets_found
uint16 targets_total
uint32 credits
uint32 max_credits
uint16[] live_uavs          # ids of UAVs answering in time
uint16[] lost_uavs          # ids marked lost (missed too many deadlines in a row)
uint32 late_commands        # commands that arrived after their step's deadline
uint8 phase                 # Observation.PHASE_*: transit (ingress) or search
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
