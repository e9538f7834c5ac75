# A flexible arm under a hub position servo, given as the state-space model a control engineer
# already has (e.g. from python-control) instead of as modes.
#
# States [hub angle, tip angle, hub rate, tip rate]; input: the hub angle setpoint of a PD servo
# (Kp = 4 N m/rad, Kd = 0.25 N m s/rad) on a 0.02 kg m^2 hub, joined by a 6 N m/rad link to a
# 0.004 kg m^2 tip; output: the tip angle. The closed loop has two pole pairs: the servo's own
# (2.05 Hz, damping ratio 0.39: heavily damped, left out) and the arm's (6.77 Hz, damping ratio
# 0.035), which becomes the mode below. `shapedesign solve` prints the derived mode; the model's
# stiffness is known to +-20 %, so the band is +-10 % in frequency.
name: flexible-arm-model
description: Flexible arm on a hub servo, modes derived from its state-space model
plant:
  ss:
    A: [[0, 0, 1, 0], [0, 0, 0, 1], [-500, 300, -12.6, 0.1], [1500, -1500, 0.5, -0.5]]
    B: [[0], [0], [200], [0]]
    C: [[0, 1, 0, 0]]
  uncertainty: 0.1                     # each mode's band: f (1 -+ 0.1)
  tolerance: 0.05                      # V <= 5 % over it
  max_damping_ratio: 0.3               # lightly damped poles only (the servo's are not)
amplitudes: {min: 0.0, max: 1.0}
objective: min-duration
