# The world's heartbeat (topic world/alive), every half second of wall time while it runs: a
# UAV or the station takes its world for alive while authentic, fresh ones come, and leaves
# once none has come for its world_grace_s (docs/ros.md, Liveness). A replayed heartbeat is
# no news: each one must be later than the last taken, by (started_ns, sequence).
std_msgs/Header header      # stamp: simulated time of the world's current step
uint64 started_ns           # when this world started: wall clock, ns since the Unix epoch
uint64 sequence             # heartbeats this world sent before this one
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
