# XY painting robot (seed section 9.2.7, Figs. 9.18-9.20): an airbrush on a two-stage vertical
# beam carried by an XY stage, with decoupled modes along X and Y.
#
# One mode per axis: the beam bends at about 2.6 Hz along X and 3.8 Hz along Y (the stages'
# PD loops shift both by +-10 % with the painting height). Shaping both axes with the same
# shaper keeps the painted path's geometry (the two axes are delayed identically, so a square
# stays a square); that shaper must then suppress both modes, each below 5 %.
name: xy-painting-robot
description: One shaper for both axes, X mode 2.6 Hz and Y mode 3.8 Hz, each +-10 %
modes:
  - frequency: {min: 2.34, max: 2.86}   # Hz, X axis
    damping_ratio: 0.02
    tolerance: 0.05
  - frequency: {min: 3.42, max: 4.18}   # Hz, Y axis
    damping_ratio: 0.02
    tolerance: 0.05
amplitudes: {min: 0.0, max: 1.0}
multimode: concurrent
objective: min-duration
