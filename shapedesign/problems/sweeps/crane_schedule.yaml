# Gain-scheduled shaper for a hoisting gantry crane with a hook and a payload below it: a double
# pendulum (Singhose, "Trajectory Planning for Flexible Robots", section 9.2.1; Singhose & Kim,
# double-pendulum cranes). With the hook on a cable of length L, the payload on rigging of
# length l and the payload-to-hook mass ratio R, the two swing frequencies are
#   w^2 = (g/2) [ (1+R)(1/L + 1/l)  -+  sqrt( (1+R)^2 (1/L + 1/l)^2 - 4 (1+R) / (L l) ) ]
# The hoist sets L (2-10 m); the controller measures it and switches shapers through the table
# this sweep builds. The first (hoist) mode gets a +-8 % band for the error of the length
# measurement and of the payload estimate, V <= 5 %; the second (payload) mode +-5 %.
# Each mode's shaper is designed on its own and the two are convolved (seed section 9.2.5):
# every cable length then gets the same nine-impulse structure, so the table interpolates
# impulse by impulse between lengths (ShaperSchedule interpolation "impulse").
# Base problem: L = 5 m.
name: crane-schedule
description: Double-pendulum crane, shaper scheduled on the hoist cable length 2-10 m
modes:
  - frequency: {min: 0.194, max: 0.228}     # Hz: mode 1 at L = 5 m, +-8 %
    damping_ratio: 0.0
    tolerance: 0.05
  - frequency: {min: 0.967, max: 1.069}     # Hz: mode 2 at L = 5 m, +-5 %
    damping_ratio: 0.0
    tolerance: 0.05
amplitudes: {min: 0.0, max: 1.0}
multimode: convolved
objective: min-duration
sweep:
  constants: {g: 9.81, rigging_length: 0.8, payload_ratio: 2.0, hoist_band: 0.08,
              payload_band: 0.05}
  grid:
    cable_length: {start: 2.0, stop: 10.0, num: 17}          # m
  derived:
    mean_term: (1 + payload_ratio) * (1 / cable_length + 1 / rigging_length)
    root_term: sqrt(mean_term ** 2 - 4 * (1 + payload_ratio) / (cable_length * rigging_length))
    hoist_frequency: sqrt(g / 2 * (mean_term - root_term)) / (2 * pi)    # Hz
    payload_frequency: sqrt(g / 2 * (mean_term + root_term)) / (2 * pi)  # Hz
  set:
    modes.0.frequency.min: (1 - hoist_band) * hoist_frequency
    modes.0.frequency.max: (1 + hoist_band) * hoist_frequency
    modes.1.frequency.min: (1 - payload_band) * payload_frequency
    modes.1.frequency.max: (1 + payload_band) * payload_frequency
  # The table is designed for +-8 % / +-5 % and checked, at and between the cable lengths, for
  # +-7.5 % / +-4.5 %: time-optimal entries touch the tolerance, and the interpolated shaper
  # between two of them needs a little room.
  schedule:
    parameter: cable_length
    frequency: hoist_frequency
    require: {hoist_band: 0.075, payload_band: 0.045}
