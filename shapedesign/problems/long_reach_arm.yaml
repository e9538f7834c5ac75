# Long-reach manipulator for cleaning nuclear-waste storage tanks (seed section 9.1, Fig. 9.1):
# a long flexible arm entering the tank through an access hole, with two significant modes.
#
# - The first bending mode of the long link, near 1.2 Hz, shifts by about +-15 % with the arm's
#   configuration and payload: hold it below 5 % over the band.
# - A base/joint mode at 4.8 Hz, well damped (zeta = 0.05) and well known: cancel it exactly,
#   with one zero derivative (ZVD-like) for some robustness to its frequency.
#
# Both modes go into one design ("concurrent"), usually shorter than convolving two shapers.
name: long-reach-arm
description: Two-mode long-reach arm, robust first mode plus ZVD-like second mode
modes:
  - frequency: {min: 1.02, max: 1.38}   # Hz, 1.2 Hz +- 15 %
    damping_ratio: 0.01
    tolerance: 0.05
  - frequency: 4.8                      # Hz
    damping_ratio: 0.05
    zero_vibration: true
    derivatives: 1
amplitudes: {min: 0.0, max: 1.0}
multimode: concurrent
objective: min-duration
