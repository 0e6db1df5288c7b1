# What the ground station radios at step k (topic /ground/radio_out; the world delivers a
# copy inside each UAV's /uavN/radio_in RadioDelivery only when that ground link's channel
# model lets it through). The station is a repeater: it repeats, unchanged and once, every
# UAV report it heard since its previous transmission. One radio packet: a link keeps or
# drops it whole. A receiver finds gaps and duplicates by seq.
std_msgs/Header header      # stamp: simulated time of step k
uint16 sender               # the station's radio id: the team size N (UAVs are 0..N-1)
uint32 seq                  # per-station sequence number, from 0, one per transmission
uint32 step                 # k
int32 cell_x                # the station's cell, 1-based
int32 cell_y
TeamMessage[] relayed       # the UAV reports heard since the previous transmission, in the order heard
uint8 phase                 # Observation.PHASE_*
PlanPacket[<=1] plan        # transit phase: the station's current plan once it has replanned,
                            #   in every packet (a lost packet is made good by the next one)
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
