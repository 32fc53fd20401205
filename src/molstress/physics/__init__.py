"""Physical terms: EOS, body forcing and drag, viscosity (pair functions in ``_terms``)."""
