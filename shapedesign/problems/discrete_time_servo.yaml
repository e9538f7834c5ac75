# Discrete-time shaper at the controller's sample time.
#
# A servo drive runs its command filter at 1 kHz and can only delay the command by whole samples.
# Rounding a continuous-time shaper's impulse times to that grid breaks it (a ZV for 37 Hz,
# zeta = 0.1 keeps about 4 % vibration at its own design frequency after rounding). Designing on
# the sample grid is exact: every impulse lies on a multiple of 1 ms, and the verifier checks the
# band with the impulses where they really are.
# Mode: 37 Hz +- 10 %, zeta = 0.1; limit 3 %.
name: discrete-time-servo
description: 1 kHz sample-grid shaper, 33.3-40.7 Hz, zeta = 0.1, vibration below 3 %
modes:
  - frequency: {min: 33.3, max: 40.7}   # Hz
    damping_ratio: 0.1
    tolerance: 0.03
amplitudes: {min: 0.0, max: 1.0}
sample_time: 0.001                      # s, the drive's 1 kHz command loop
objective: min-duration
