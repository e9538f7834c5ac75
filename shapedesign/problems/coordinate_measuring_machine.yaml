# Moving-bridge coordinate measuring machine (seed section 9.1, Figs. 9.3-9.4; Singhose, Singer
# & Seering, "Improving repeatability of coordinate measuring machines with shaped command
# signals", Precision Engineering 18, 1996).
#
# The bridge and the probe quill deflect when the bridge accelerates, and the probe must not
# touch the part while it still rings. The first bridge mode sits near 9.5 Hz with about 3 %
# damping, but it moves by roughly +-10 % as the carriage travels along the bridge and the quill
# extends. Repeatability demands a tighter limit than usual: 2 % residual vibration.
name: cmm-bridge
description: CMM bridge mode 8.6-10.4 Hz, zeta = 0.03, residual vibration below 2 %
modes:
  - frequency: {min: 8.6, max: 10.4}   # Hz
    damping_ratio: 0.03
    tolerance: 0.02
amplitudes: {min: 0.0, max: 1.0}
objective: min-duration
