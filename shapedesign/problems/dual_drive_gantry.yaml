# A gantry beam driven by two belt drives, one at each end (Pao 1999; seed §9.2.8).
# Numbers from the model in shapedesign.plants.gantry.DualDriveGantry: beam and carriages
# 40 kg, belt stiffness 19.74 N/mm per side, yaw inertia 1.736 kg m^2, 1 m between the belts:
#   common (translation) mode  f = sqrt(2 k / m) / (2 pi)          = 5.0 Hz
#   racking (yaw) mode         f = sqrt(k L^2 / (2 J)) / (2 pi)    = 12.0 Hz
# The design bands allow +-10 % (common) and about +-8 % (racking) for payload and belt wear.
name: dual-drive-gantry
description: >-
  A gantry beam driven by two motors, one at each end. Moving both ends together excites the
  translation mode through both motors alike; the racking (yaw) mode is excited by the two
  motors with opposite sign, so a move with equal steps on both cancels it at its source. One
  shaper per motor, designed together: the joint design shapes for the translation mode only,
  where independent shapers, one per motor, must each suppress both modes.
inputs: 2                       # input 0: left belt drive, input 1: right belt drive
directions: [1.0, 1.0]          # the move: equal steps on both ends (a straight gantry move)
modes:
  - frequency: {min: 4.5, max: 5.5}       # Hz: translation of the beam on its belts
    damping_ratio: 0.02
    tolerance: 0.05
    participation: [0.5, 0.5]             # end deflection per metre of each motor's step
  - frequency: {min: 11.0, max: 13.0}     # Hz: racking (yaw of the beam)
    damping_ratio: {min: 0.0, max: 0.05}
    tolerance: 0.05
    participation: [-0.5, 0.5]            # the two motors twist the beam in opposite senses
amplitudes: {min: 0.0, max: 1.0}
objective: min-duration
