# paper: the paper's particle numbers, neighbours and times, for a cluster (SLURM profile).
# output.map_times of the gap and two-planet groups: the frames of the animations (rules animate_*,
# workflow/rules/figures.smk), taken by the animated runs only (gap_nu1_h0.05, two_planets_relax,
# two_planets_free); the other runs write only the maps their figures need (Figs. 1, 4, A.4).
description: "paper: 3.2e5-3.6e5 particles, 100 neighbours, the paper's times and boundaries"
threads: 8
groups:
  gap:
    until: 100.0
    profile_times: [1.0, 10.0, 20.0, 50.0, 100.0]
    map_time: 10.0
    set:
      output: {checkpoint_every: 2.0, record_every: 0.05, profile_every: 1.0, profile_bins: 200, map_pixels: 512,
               map_times: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80, 85, 90,
                           95, 100]}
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
      output: {checkpoint_every: 2.0, record_every: 0.1, profile_every: 1.0, profile_bins: 200, map_pixels: 256,
               map_times: [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 160,
                           170, 180, 190, 200]}
  two_planets:
    until: 30000.0
    set:
      output: {checkpoint_every: 200.0, record_every: 10.0, profile_every: 1000.0, profile_bins: 200, map_pixels: 256,
               map_times: [1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000, 10000, 11000,
                           12000, 13000, 14000, 15000, 16000, 17000, 18000, 19000, 20000, 21000,
                           22000, 23000, 24000, 25000, 26000, 27000, 28000, 29000, 30000]}
  ring:
    until: 6.0e+5
    profile_times: [0.0, 3.0e+5, 6.0e+5]
    set:
      output: {checkpoint_every: 5.0e+4, record_every: 1.0e+4, profile_every: 1.0e+5, profile_bins: 80, map_pixels: 16}
