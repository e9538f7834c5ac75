# Disk-drive head tester (seed section 9.2.7: shaping raised a head tester's throughput): the
# move-and-settle cycle has a fixed time budget, so the shaper may last at most 12 ms, and the
# question is how little vibration that buys over the arm's uncertain mode (about 110 Hz,
# +-20 % between heads). Objective: minimise the worst residual vibration over the band at the
# given duration (minimax).
name: head-tester-fixed-duration
description: Least worst-case vibration over 88-132 Hz within 12 ms
modes:
  - frequency: {min: 88.0, max: 132.0}   # Hz
    damping_ratio: 0.02
amplitudes: {min: 0.0, max: 1.0}
objective: min-vibration
max_duration: 0.012                      # s
