# 3D-printer X axis tuned from a measured resonance spectrum.
#
# problems/data/printer_resonances.csv has the column layout of a printer's resonance test
# (freq, psd_x, psd_y, psd_z, psd_xyz; PSD in (mm/s^2)^2/Hz). It is synthetic, made by
# problems/data/make_printer_spectrum.py: the X axis has its main resonance at 45 Hz and a
# smaller one at 78 Hz. Rather than pick one frequency, weight the residual vibration at every
# measured frequency by the measured power, sum(w_k V(f_k)^2), and minimise that for a shaper
# no longer than 25 ms (the smoothing a print can afford: about one period at 40 Hz).
name: printer-x-axis
description: Printer X axis, minimum PSD-weighted vibration within 25 ms
spectrum:
  file: data/printer_resonances.csv    # relative to this file
  frequency_column: freq
  column: psd_x
amplitudes: {min: 0.0, max: 1.0}
objective: min-weighted-vibration
max_duration: 0.025                    # s
resolution:
  time_step: 0.0001                    # s: 250 grid slots; the default 0.1 ms / 3 gives the
                                       # same weighted vibration (to 4 digits) 10x slower
# Kalico (a Klipper fork) loads custom shapers of up to 25 impulses and 0.2 s, so the unlimited
# optimum (six impulses) loads as it is: shapedesign export x.json --format kalico.
firmware: kalico
