# The lossy scenario with a ground station: the same 15-cell, 50 % bursty UAV links, plus a
# station at the grid's centre that repeats what it hears (seed 000's ground station as the
# team's relay). Its links reach 36 cells, the whole grid, and are as bursty.
name: relay
description: >
  The lossy scenario (15-cell range, Gilbert-Elliott bursts, OLFO teammates) with a ground
  station at (25, 25) whose links reach the whole grid with the same bursty loss, and
  reports that repeat the sender's last 12 readings.
grid: {width: 50, height: 50}
k_max: 625          # the exhaustive-search horizon: one 25x25 quadrant per vehicle
seed: 0
planner: mppp     # es | ppp | mppp (or any registered planner)
vehicles:           # start cell and initial heading (degrees, counter-clockwise from +x)
  - {start: [1, 1], heading: 45}
  - {start: [50, 1], heading: 135}
  - {start: [1, 50], heading: 315}
  - {start: [50, 50], heading: 225}
prior:
  peaks:
    - {centre: [40, 40], height: 3, width: 4}
    - {centre: [6, 46], height: 2, width: 4}
    - {centre: [50, 6], height: 1, width: 4}
targets:            # one per peak, same order; priority = mission credits
  - {cell: [40, 36], priority: 3, peak: 0}
  - {cell: [10, 46], priority: 2, peak: 1}
  - {cell: [46, 6], priority: 1, peak: 2}
comms:
  range: 15
  gilbert_elliott: {p_good_to_bad: 0.2, p_bad_to_good: 0.2, loss_good: 0.0, loss_bad: 1.0}
teammates:
  policy: olfo
  thresholds: [1, 3, 6, 12]
  max_order: 2
  order: null         # chosen from data (BIC)
radio:
  resend_window: 12   # each report repeats the sender's last 12 readings
ground:
  cell: [25, 25]
  comms:              # the station's links: their own class (absent: the UAV links' model)
    range: 36
    gilbert_elliott: {p_good_to_bad: 0.2, p_bad_to_good: 0.2, loss_good: 0.0, loss_bad: 1.0}
  repeat: freshest    # each packet also repeats every silent UAV's latest report (once: new ones only)
