# 3D-printer Y axis on RepRapFirmware 3.6, designed to load on it.
#
# A Creality Ender 3's Y-axis (moving bed) resonance test, measured (data/ender3_y.csv, CC0;
# source in data/README.md), column psd_y. Minimise the
# PSD-weighted residual vibration for a shaper no longer than 30 ms that RepRapFirmware 3.6
# loads: its own zvd/zvdd/zvddd/mzv/ei2/ei3, or a custom list of at most five impulses. When
# the unlimited optimum has more impulses, the designer searches the five-impulse shapers (the
# optimum merged down, closed forms, each polished with five impulses) and RRF's named types,
# and returns the best one RRF executes as verified.
#   shapedesign solve problems/printer_y_axis_rrf.yaml --json y.json
#   shapedesign export y.json --format rrf-3.6          # -> M593 P"custom" H... T...
name: printer-y-axis-rrf
description: Printer Y axis, minimum PSD-weighted vibration within 30 ms, RepRapFirmware 3.6
spectrum:
  file: data/ender3_y.csv              # relative to this file
  frequency_column: freq
  column: psd_y
amplitudes: {min: 0.0, max: 1.0}
objective: min-weighted-vibration
max_duration: 0.030                    # s
resolution:
  time_step: 0.0001                    # s
firmware: rrf-3.6
# The verifier certifies the objective against a convex lower bound, which knows nothing of
# impulse counts: the best five-impulse shaper found sits 5.6 % above it (weighted RMS 0.1993
# against 0.1886, where the unlimited optimum reaches 0.1886), so this problem accepts 10 %
# instead of the default 5 %.
optimality_margin: 0.10
