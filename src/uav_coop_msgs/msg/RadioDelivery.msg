# World -> one UAV at step k (topic /uavN/radio_in): the teammates' TeamMessages that the
# channel model delivered to this UAV during step k, unchanged, in sender order; possibly
# none. Exactly one per live UAV and step, so it also closes step k's radio traffic: the
# UAV plans once it has it. (One delivery per receiver and step instead of one message per
# copy: N instead of N*(N-1) publications a step; tests/bench/results/lockstep.md.)
std_msgs/Header header      # stamp: simulated time of step k
uint32 step                 # k: the step during which these messages were delivered
uint16 receiver             # this UAV's id
TeamMessage[] messages      # the delivered copies; a receiver finds gaps and duplicates by seq
