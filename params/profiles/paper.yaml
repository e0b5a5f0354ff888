# paper: the paper's particle numbers, neighbours and times, for a cluster (SLURM profile).
description: "paper: 3.2e5-3.6e5 particles, 100 neighbours, the paper's times and boundaries"
threads: 8
groups:
  gap:
    until: 100.0
    profile_times: [1.0, 10.0, 20.0, 50.0, 100.0]
    map_time: 10.0
    set:
      output: {checkpoint_every: 2.0, record_every: 0.05, profile_every: 1.0, profile_bins: 200, map_pixels: 512}
  migration_relax:
    until: 100.0
    set:
      output: {checkpoint_every: 2.0, record_every: 0.1, profile_every: 10.0, profile_bins: 200, map_pixels: 16}
  migration:
    until: 30900.0
    set:
      output: {checkpoint_every: 200.0, record_every: 10.0, profile_every: 1000.0, profile_bins: 200, map_pixels: 16}
  two_planets_relax:
    until: 200.0
    profile_times: [1.0, 10.0, 50.0, 100.0, 200.0]
    set:
      output: {checkpoint_every: 2.0, record_every: 0.1, profile_every: 1.0, profile_bins: 200, map_pixels: 16}
  two_planets:
    until: 30000.0
    set:
      output: {checkpoint_every: 200.0, record_every: 10.0, profile_every: 1000.0, profile_bins: 200, map_pixels: 16}
  ring:
    until: 6.0e+5
    profile_times: [0.0, 3.0e+5, 6.0e+5]
    set:
      output: {checkpoint_every: 5.0e+4, record_every: 1.0e+4, profile_every: 1.0e+5, profile_bins: 80, map_pixels: 16}
