# The floating oscillator of floating_oscillator.yaml with a robust time-optimal command:
# the terminal state and its first derivative with respect to the spring mode's frequency
# vanish (Liu & Wie 1992; Singh & Vadali 1993), so a spring stiffness a little off its
# nominal 1 N/m still leaves little residual vibration. Expect five switches and a longer move.
kind: command
name: robust-floating-oscillator
description: Floating oscillator, robust time-optimal command (one frequency derivative)
plant: {type: two_mass, m1: 1.0, m2: 1.0, k: 1.0}   # kg, kg, N/m
distance: 1.0                                      # m
u_max: 1.0                                         # N
robust_derivatives: 1
