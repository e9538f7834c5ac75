# 3D-printer X axis tuned from a real resonance measurement.
#
# problems/data/ender3_x.csv is a Creality Ender 3's X-axis resonance test as Klipper's
# TEST_RESONANCES wrote it (freq, psd_x, psd_y, psd_z, psd_xyz; PSD in (mm/s^2)^2/Hz; CC0, source
# in problems/data/README.md). Its X column peaks at 45 Hz, with more power near 60 Hz in the
# other axes. Rather than pick one frequency, weight the residual vibration at every measured
# frequency by the measured power, sum(w_k V(f_k)^2), and minimise that for a shaper no longer
# than 25 ms (the smoothing a print can afford: about one period at 40 Hz).
#
# For the printer firmware's own score (vibrations over damping 0.075-0.15, smoothing with the
# square-corner velocity, max_accel) and a shaper the firmware loads, use
#   shapedesign tune problems/data/ender3_x.csv --firmware kalico-bleeding-edge
name: printer-x-axis
description: Ender 3 X axis (measured), minimum PSD-weighted vibration within 25 ms
spectrum:
  file: data/ender3_x.csv              # relative to this file
  frequency_column: freq
  column: psd_x
amplitudes: {min: 0.0, max: 1.0}
objective: min-weighted-vibration
max_duration: 0.025                    # s
resolution:
  time_step: 0.0001                    # s: 250 grid slots
# Kalico bleeding-edge-v2 (a Klipper fork; its main branch has no custom type) loads custom
# shapers of up to 5 pulses within 0.2 s: the designer keeps within them, and
# shapedesign export x.json --format kalico-bleeding-edge writes the config.
firmware: kalico-bleeding-edge
