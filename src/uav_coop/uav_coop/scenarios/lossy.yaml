# The default search under bad links (seed 000 §3 meets seed 001): a 15-cell radio range and
# bursty Gilbert-Elliott loss (50 % on average, bursts of 5 steps), with OLFO teammates.
name: lossy
description: >
  The default scenario's team, prior and targets; links limited to 15 cells and bursty
  (Gilbert-Elliott: good -> bad 0.2, bad -> good 0.2 per step, all messages lost in the bad
  state), and UAVs that predict teammates they have not heard from (OLFO).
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
