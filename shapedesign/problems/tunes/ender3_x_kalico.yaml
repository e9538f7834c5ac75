# A printer tune from a real resonance measurement: the best shaper Kalico loads for it.
#
# data/ender3_x.csv is a Creality Ender 3's X-axis resonance test as Klipper's TEST_RESONANCES
# wrote it (CC0; source in data/README.md). The tune fits Kalico's built-in shapers to it the
# way its calibration does, takes the smoothing of the one it would recommend as the bound,
# and tunes the shaper of least vibrations at that smoothing among what Kalico main loads: its
# named types only (no custom type on main; --firmware kalico-bleeding-edge loads custom lists
# of at most 5 pulses within 0.2 s). Every figure is that of the shaper Kalico executes for the
# printed config text.
#   shapedesign solve problems/tunes/ender3_x_kalico.yaml --json x.json --plot x.png
# is the same run as
#   shapedesign tune problems/data/ender3_x.csv --firmware kalico --json x.json --plot x.png
kind: tune
name: ender3-x-kalico
description: Ender 3 X axis (measured), the least-vibration shaper Kalico loads
measurement: ../data/ender3_x.csv      # relative to this file
firmware: kalico
axis: xyz                              # the sum of the three series, as the calibration uses
scv: 5.0                               # mm/s, square-corner velocity (the printer's setting)
# max_smoothing: 0.12                  # mm; default: the smoothing of the calibration's pick
