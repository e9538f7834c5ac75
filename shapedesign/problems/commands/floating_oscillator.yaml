# Time-optimal rest-to-rest move of a floating oscillator (seed section 9.2.8; Singer & Seering;
# Liu & Wie 1992): two unit masses joined by a unit spring, a force of at most 1 N on the
# first, move both by 1 m and stop with the spring relaxed and nothing moving.
# The optimum is bang-bang with three switches, antisymmetric about t_f / 2. The robust variant
# (robust_derivatives: 1) also zeroes the terminal state's derivative with respect to the
# spring mode's frequency: five switches and a longer move (robust_floating_oscillator.yaml).
kind: command
name: floating-oscillator
description: Two-mass floating oscillator, |u| <= 1 N, 1 m rest-to-rest, time-optimal
plant: {type: two_mass, m1: 1.0, m2: 1.0, k: 1.0}   # kg, kg, N/m
distance: 1.0                                      # m
u_max: 1.0                                         # N
robust_derivatives: 0
# Grid LPs by HiGHS dual simplex (the default); --backend clarabel or solver: {backend: clarabel}
# gives the same final time through a vertex-cleaning step.
solver: {backend: highs}
