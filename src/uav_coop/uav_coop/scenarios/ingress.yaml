# Ingress then search (seed 000 §4, then seed 001): four UAVs take off from the west edge,
# cross hostile ground to ingress points on the edge of the search area along the ground
# station's Pareto reference paths, refine them online (foraging, Dubins cars), avoid a
# pop-up threat that appears in flight, and then search the eastern area for three targets.
# Links are range-limited and bursty; the ground station that replans after the pop-up
# reaches the UAVs over lossy links too. Cells are 1-based [x, y].
name: ingress
description: >
  Ingress then search. Four UAVs cross from the west edge to ingress points at x = 30, in
  reverse order so that their paths must cross, past three known hostile areas and two
  possible pop-up areas; the real pop-up threat appears at step 12 in the lower corridor
  and is detected within 8 cells. The station at (1, 25) replans when the first report of
  it reaches it. Then MPPP search of the east for three targets. UAV links: 15 cells,
  bursty loss (a third on average); the station's links: 40 cells, the same loss.
grid: {width: 50, height: 50}
k_max: 625
seed: 0
planner: mppp
vehicles:           # take-off cell; heading (degrees) at take-off
  - {start: [1, 8], heading: 0}
  - {start: [1, 20], heading: 0}
  - {start: [1, 32], heading: 0}
  - {start: [1, 44], heading: 0}
prior:
  peaks:
    - {centre: [44, 40], height: 3, width: 4}
    - {centre: [38, 20], height: 2, width: 4}
    - {centre: [46, 6], height: 1, width: 4}
targets:
  - {cell: [44, 36], priority: 3, peak: 0}
  - {cell: [41, 22], priority: 2, peak: 1}
  - {cell: [42, 6], priority: 1, peak: 2}
comms:
  range: 15
  gilbert_elliott: {p_good_to_bad: 0.1, p_bad_to_good: 0.2, loss_good: 0.0, loss_bad: 1.0}
teammates:
  policy: olfo
  thresholds: [1, 3, 6, 12]
  max_order: 2
  order: null
radio:
  resend_window: 12
ground:
  cell: [1, 25]
  comms:
    range: 40
    gilbert_elliott: {p_good_to_bad: 0.1, p_bad_to_good: 0.2, loss_good: 0.0, loss_bad: 1.0}
  repeat: freshest
transit:
  goals: [[30, 42], [30, 32], [30, 20], [30, 8]]   # ingress points, one per UAV
  hostile:
    - {centre: [16, 26], intensity: 0.25, radius: 5}
    - {centre: [9, 40], intensity: 0.15, radius: 3}
    - {centre: [22, 10], intensity: 0.15, radius: 3}
  popup_areas:
    - {centre: [17, 15], probability: 0.3, intensity: 0.3, radius: 3}
    - {centre: [20, 38], probability: 0.2, intensity: 0.3, radius: 3}
  popup: {centre: [16, 15], intensity: 0.4, radius: 3, step: 12, detect_range: 8}
  dubins: {speed: 0.5, min_turn_radius: 1.5}
  lambdas: [0.25, 0.25, 0.25, 0.25]
  max_steps: 300
