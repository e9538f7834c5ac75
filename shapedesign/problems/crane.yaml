# Overhead gantry crane with a hoisted payload (Singhose, "Trajectory Planning for Flexible
# Robots", section 9.2.1, Figs. 9.6-9.9).
#
# The payload swings as a pendulum at f = sqrt(g / L) / (2 pi). The hoist changes the cable
# length L between transports, from 3.0 m to 6.0 m here, so the shaper must hold the sway below
# 5 % of the unshaped sway over the whole band of pendulum frequencies:
#   L = 6.0 m  ->  f = sqrt(9.81 / 6.0) / (2 pi) = 0.2035 Hz
#   L = 3.0 m  ->  f = sqrt(9.81 / 3.0) / (2 pi) = 0.2878 Hz
# Air drag on the payload is negligible: damping ratio 0.
# The band is about 34 % wide, a little narrower than an EI shaper's 40 %, so expect a
# three-impulse shaper about one pendulum period long (about 4.1 s).
name: gantry-crane-hoist
description: Crane payload sway below 5 % for any cable length from 3 m to 6 m
modes:
  - frequency: {min: 0.2035, max: 0.2878}   # Hz, from the cable-length range above
    damping_ratio: 0.0
    tolerance: 0.05                         # residual sway / unshaped sway
amplitudes: {min: 0.0, max: 1.0}            # positive shaper: the trolley never backs up
objective: min-duration
