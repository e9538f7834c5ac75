"""The ground floor: helpers every other room may import, importing no room above them.

:mod:`.validation` (argument checks), :mod:`.sample_grid` (the round, linear and
phase-preserving splits onto a controller's sample grid), :mod:`.discretize` (their function
forms on a shaper), :mod:`.atomic` (all-or-none output files), :mod:`.blas` (BLAS thread limits
for worker processes), :mod:`.ranges` (``START:STOP:COUNT`` value lists).
"""
