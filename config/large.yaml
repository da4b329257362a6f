# The larger study: merged over config/config.yaml with `snakemake --configfile config/large.yaml`
# (or `make report CONFIG=...` with a full copy). Each key's reason is the comment on its line.
trajectories:
  cbers2:  # the default's satellite, the whole pass instead of the 120 s around its culmination
    source: tle  # as in config/config.yaml
    catalog: 28057  # CBERS 2 in sgp4's verification TLEs
    station: [-22.6847, -44.9845, 570.0]  # Cachoeira Paulista, Brazil (deg, deg, m)
    min_elevation_deg: 10  # from the rise through 10 deg to the set through it
    pass: 0  # the first pass after the epoch, through the keyhole
    window_s: null  # the whole pass (the default keeps the 120 s around the culmination)
