# Gantry crane (seed section 9.2.1): the fastest trolley move of 2 m with the trolley
# acceleration limited to 0.5 m/s^2, the payload hanging on a 4 m cable
# (pendulum f = sqrt(9.81 / 4) / (2 pi) = 0.249 Hz), ending with the payload at rest.
# The check simulates the nonlinear pendulum, not the linear model the command was built on.
kind: command
name: crane-move
description: Crane, 2 m trolley move, |a| <= 0.5 m/s^2, 4 m cable, no residual sway
plant: {type: crane, cable_length: 4.0}   # m
distance: 2.0                             # m
u_max: 0.5                                # m/s^2, trolley acceleration
# The command is exact for the linearised pendulum; on the nonlinear one the 5-degree sway of
# this move leaves about 0.3 mm of terminal error, far below a 2 mm placement tolerance:
verify_tolerance: 1.0e-3                  # relative to the 2 m move: 2 mm
