# Robustness to both frequency and damping (seed section 9.2.4, Fig. 9.14).
#
# The seed chapter's three-dimensional sensitivity curve shows a shaper designed to suppress
# vibration between 0.7 and 1.3 Hz and over damping ratios from 0 to 0.2. Here the same kind of
# requirement on a smaller box, typical of a servo-controlled axis whose effective damping
# depends on the controller gains: 0.8-1.2 Hz and zeta from 0 to 0.1, 5 % residual vibration
# everywhere in the box (the verifier checks the whole box, not only its corners).
name: damping-range
description: 5 % vibration over 0.8-1.2 Hz and damping ratio 0-0.1
modes:
  - frequency: {min: 0.8, max: 1.2}         # Hz
    damping_ratio: {min: 0.0, max: 0.1}
    tolerance: 0.05
amplitudes: {min: 0.0, max: 1.0}
objective: min-duration
