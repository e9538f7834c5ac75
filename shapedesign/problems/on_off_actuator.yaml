# Unity-magnitude shaper for an on/off actuator (Singhose, Singer & Seering 1997).
#
# Reaction jets on a flexible spacecraft appendage, or a pneumatic valve, can only be fully on or
# off. The shaped "step" must then switch between 0 and 1 only: impulse amplitudes of +-1 and
# running sums kept inside [0, 1], so the command is on - off - on. Negative impulses let the
# shaper be much shorter than any positive one: the known optimum for an undamped mode is UM-ZV,
# impulses 1, -1, 1 at 0, T/6, T/3 (a third of a period instead of ZV's half).
# Appendage mode: 0.5 Hz, practically undamped.
name: on-off-thruster
description: Unity-magnitude zero-vibration shaper, 0.5 Hz appendage mode
modes:
  - frequency: 0.5          # Hz
    damping_ratio: 0.0
    zero_vibration: true
amplitudes: {min: -1.0, max: 1.0}     # negative impulses allowed
partial_sums: {min: 0.0, max: 1.0}    # the shaped command never leaves the actuator's range
objective: min-duration
