# quick (the default): every run and figure at low resolution and shortened times, < 15 min on
# 2 cores. Deviations from the paper: a few thousand particles instead of ~3e5, 32-50 neighbours
# instead of 100, the inner boundary at 2.5-3 AU instead of 1-2 AU (the inner edge sets the
# timestep), 20 orbits instead of 100 for the gap runs, 10 orbits of relaxation, 300 yr of
# migration instead of 30,000 yr, 200 instead of 500 steps per orbit of a free planet; individual
# timesteps in the disc runs (1.26x less CPU than global steps on the gap disc).
# output.map_times of the gap and two-planet groups: the frames of the animations (rules animate_*,
# workflow/rules/figures.smk), taken by the animated runs only (gap_nu1_h0.05, two_planets_relax,
# two_planets_free); the other runs write only the maps their figures need (Figs. 1, 4, A.4).
description: "quick: 3000-5000 particles, r_in 2.5-3 AU, 20 orbits of gap opening, 300 yr of migration"
threads: 1
groups:
  gap:
    until: 20.0
    profile_times: [1.0, 5.0, 10.0, 20.0]
    map_time: 10.0
    set:
      disc: {n_particles: 4000, r_in: 2.5}
      sph: {n_neighbours: 50}
      integrator: {individual: true}
      output: {checkpoint_every: 5.0, record_every: 0.1, profile_every: 1.0, profile_bins: 25, map_pixels: 160, progress_every: 30,
               map_times: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]}
  migration_relax:
    until: 10.0
    set:
      disc: {n_particles: 3000, r_in: 2.5}
      sph: {n_neighbours: 50}
      integrator: {individual: true}
      output: {checkpoint_every: 5.0, record_every: 0.1, profile_every: 5.0, profile_bins: 25, map_pixels: 16, progress_every: 30}
  migration:
    until: 300.0
    set:
      integrator: {body_steps_per_orbit: 200, individual: true}
      output: {checkpoint_every: 50.0, record_every: 2.0, profile_every: 300.0, profile_bins: 25, map_pixels: 16, progress_every: 30}
  two_planets_relax:
    until: 10.0
    profile_times: [1.0, 5.0, 10.0]
    set:
      disc: {n_particles: 4000, r_in: 3.0}
      sph: {n_neighbours: 50}
      integrator: {individual: true}
      output: {checkpoint_every: 5.0, record_every: 0.1, profile_every: 1.0, profile_bins: 30, map_pixels: 128, progress_every: 30,
               map_times: [0, 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5, 5.5, 6, 6.5, 7, 7.5, 8, 8.5,
                           9, 9.5, 10]}
  two_planets:
    until: 300.0
    set:
      integrator: {body_steps_per_orbit: 200, individual: true}
      output: {checkpoint_every: 50.0, record_every: 2.0, profile_every: 300.0, profile_bins: 30, map_pixels: 128, progress_every: 30,
               map_times: [10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 160,
                           170, 180, 190, 200, 210, 220, 230, 240, 250, 260, 270, 280, 290, 300]}
  ring:
    until: 6.0e+5
    profile_times: [0.0, 3.0e+5, 6.0e+5]
    set:
      ring: {n_particles: 10000}
      sph: {n_neighbours: 50}
      output: {checkpoint_every: 3.0e+5, record_every: 2.0e+4, profile_every: 1.0e+5, profile_bins: 30, map_pixels: 16, progress_every: 30}
