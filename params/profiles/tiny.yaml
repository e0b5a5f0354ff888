# tiny: the smoke test of the test suite (tests/test_workflow.py). A few hundred particles,
# fractions of an orbit: checks that every rule, figure and the summary work, nothing physical.
# output.map_times of the gap and two-planet groups: the frames of the animations (rules animate_*,
# workflow/rules/figures.smk), taken by the animated runs only (gap_nu1_h0.05, two_planets_relax,
# two_planets_free); the other runs write only the maps their figures need (Figs. 1, 4, A.4).
description: "smoke test: ~600 particles, fractions of an orbit, ~10 yr of migration"
threads: 1
groups:
  gap:
    until: 1.0                      # orbits of the planet at 5.2 AU
    profile_times: [0.5, 1.0]       # Fig. 2
    map_time: 0.5                   # Figs. 1, A.4
    set:
      disc: {n_particles: 600, r_in: 3.0, r_out: 8.0}
      sph: {n_neighbours: 30}
      output: {checkpoint_every: 0.5, record_every: 0.05, profile_every: 0.25, profile_bins: 10, map_pixels: 48, progress_every: 30,
               map_times: [0, 0.25, 0.5, 0.75, 1]}
  migration_relax:
    until: 0.5
    set:
      disc: {n_particles: 600, r_in: 3.0, r_out: 10.0}
      sph: {n_neighbours: 30}
      output: {checkpoint_every: 0.5, record_every: 0.05, profile_every: 0.5, profile_bins: 10, map_pixels: 16, progress_every: 30}
  migration:
    until: 6.0                      # yr after the release
    set:
      integrator: {body_steps_per_orbit: 100}
      output: {checkpoint_every: 3.0, record_every: 0.5, profile_every: 6.0, profile_bins: 10, map_pixels: 16, progress_every: 30}
  two_planets_relax:
    until: 0.5                      # orbits of the inner planet
    profile_times: [0.25, 0.5]      # Fig. 7
    set:
      disc: {n_particles: 800, r_in: 3.0, r_out: 14.0}
      sph: {n_neighbours: 30}
      output: {checkpoint_every: 0.5, record_every: 0.05, profile_every: 0.25, profile_bins: 15, map_pixels: 48, progress_every: 30,
               map_times: [0, 0.1, 0.2, 0.3, 0.4, 0.5]}
  two_planets:
    until: 6.0                      # yr after the release
    set:
      integrator: {body_steps_per_orbit: 100}
      output: {checkpoint_every: 3.0, record_every: 0.5, profile_every: 6.0, profile_bins: 15, map_pixels: 48, progress_every: 30,
               map_times: [1, 2, 3, 4, 5, 6]}
  ring:
    until: 6.0e+5                   # s
    profile_times: [0.0, 3.0e+5, 6.0e+5]   # Figs. A.1-A.3, A.5
    set:
      ring: {n_particles: 600}
      sph: {n_neighbours: 30}
      output: {checkpoint_every: 3.0e+5, record_every: 1.0e+5, profile_every: 1.0e+5, profile_bins: 15, map_pixels: 16, progress_every: 30}
