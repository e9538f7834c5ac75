name: dual-drive-gantry
description: >-
  A gantry beam driven by two motors, one at each end (Pao 1999; seed §9.2.8). Moving both
  ends together excites the beam's first bending mode through both motors alike (common
  mode); the racking mode, the beam yawing about its centre, is excited by the two motors with
  opposite sign, so a move with equal steps on both cancels it at its source. One shaper per
  motor, designed together: the joint design needs to shape for the common mode only, where
  independent shapers, one per motor, must each suppress both modes.
inputs: 2                       # motor at the left end, motor at the right end
directions: [1.0, 1.0]          # the move: equal steps on both (a straight gantry move)
modes:
  - frequency: {min: 4.5, max: 5.5}       # Hz: bending of the beam on its carriages
    damping_ratio: 0.02
    tolerance: 0.05
    participation: [1.0, 1.0]             # both motors push the beam the same way
  - frequency: {min: 11.0, max: 13.0}     # Hz: racking (yaw of the beam)
    damping_ratio: {min: 0.0, max: 0.05}
    tolerance: 0.05
    participation: [0.8, -0.8]            # the motors twist the beam in opposite senses
amplitudes: {min: 0.0, max: 1.0}
objective: min-duration
