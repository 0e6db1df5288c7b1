# World -> one UAV at step k (topic /uavN/radio_in): the teammates' TeamMessages that the
# channel model delivered to this UAV during step k, unchanged, in sender order; possibly
# none. Exactly one per live UAV and step, so it also closes step k's radio traffic: the
# UAV plans once it has it. (One delivery per receiver and step instead of one message per
# copy: N instead of N*(N-1) publications a step; tests/bench/results/lockstep.md.)
std_msgs/Header header      # stamp: simulated time of step k
uint32 step                 # k: the step during which these messages were delivered
uint16 receiver             # this UAV's id
TeamMessage[] messages      # the delivered copies; a receiver finds gaps and duplicates by seq
GroundReport[] ground_reports  # the ground station's transmissions delivered to this UAV during
                            #   step k (none without a station); their repeats are news only
                            #   once: by sender and seq they may duplicate a direct copy
# To the ground station (topic /ground/radio_in) it carries the UAV reports its uplinks let
# through, receiver = N, and no ground_reports.
uint8 phase                 # Observation.PHASE_*
TransitReport[] transit_reports  # transit phase: the delivered UAV reports, in sender order
PlanPacket[] news           # transit without a ground station: at most one, the replan after the
                            #   pop-up threat's detection, which every UAV has at once (no radio)
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
