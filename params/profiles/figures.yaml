# figures: the paper's set-ups and simulated times, sized for one night on 2 cores with the
# default (quiet) scheme, whose held annuli keep the discs from draining, so every run costs its
# full particle number to the end (the paper scheme's discs emptied, which made the old profile
# take 15 min). Discs as in the paper: reference 1-10 AU, migration 1-13 AU with 3.33e-3 Msun,
# two planets 2-20 AU. Deviations: 10,000-16,000 disc particles (h/H at 5.2 AU 1.1-2.0) instead of
# 3e5, 60 neighbours, 200 steps per orbit of a free planet, individual timesteps in the disc runs
# (2.4x less CPU than global steps on the 1-10 AU disc: docs/performance.md). The gap runs use the
# meshless finite-mass scheme at 56,000 particles (h/H 0.61), the least CPU that brings the reference
# gap within L1 0.10 of a grid code (docs/stability.md); Fig. A.4's XSPH pair (group xsph) stays on
# the default SPH scheme, since the MFM has no XSPH.
# Profile bins are at least the initial particle spacing (mass-binned profiles of the
# ring lattice alias otherwise).
# output.map_times of the gap and two-planet groups: the frames of the animations (rules animate_*,
# workflow/rules/figures.smk), taken by the animated runs only (gap_nu1_h0.05, two_planets_relax,
# two_planets_free); the other runs write only the maps their figures need (Figs. 1, 4, A.4).
description: "figures: paper set-ups and times; gap runs on scheme mfm at 56000 particles, the others 10000-16000; individual steps (one night on 2 cores)"
threads: 1
groups:
  gap:
    until: 100.0
    profile_times: [1.0, 10.0, 20.0, 50.0, 100.0]
    map_time: 10.0
    set:
      scheme: mfm                               # the setting of least CPU for L1 <= 0.10 against the
      disc: {n_particles: 56000}                # grid code at 10 and 20 orbits (docs/stability.md,
      viscosity: {bulk: false, xsph: false}     # "The MFM against the grid"); the SPH terms off
      sph: {n_neighbours: 60}
      integrator: {individual: true}
      output: {checkpoint_every: 10.0, record_every: 0.1, profile_every: 1.0, profile_bins: 50, map_pixels: 256,
               map_times: [0, 4, 8, 12, 16, 20, 24, 28, 32, 36, 40, 44, 48, 52, 56, 60, 64, 68, 72,
                           76, 80, 84, 88, 92, 96, 100]}
  xsph:   # Fig. A.4: the reference model with and without XSPH, on the default (SPH) scheme; maps at 10 orbits
    until: 10.0
    set:
      disc: {n_particles: 16000}
      sph: {n_neighbours: 60}
      integrator: {individual: true}
      output: {checkpoint_every: 10.0, record_every: 0.1, profile_every: 1.0, profile_bins: 50, map_pixels: 256}
  migration_relax:
    until: 100.0
    set:
      disc: {n_particles: 10000}
      sph: {n_neighbours: 60}
      integrator: {individual: true}
      output: {checkpoint_every: 10.0, record_every: 0.5, profile_every: 10.0, profile_bins: 30, map_pixels: 16}
  migration:
    until: 30900.0
    set:
      integrator: {body_steps_per_orbit: 200, individual: true}
      output: {checkpoint_every: 1000.0, record_every: 20.0, profile_every: 1000.0, profile_bins: 30, map_pixels: 16}
  two_planets_relax:
    until: 200.0
    profile_times: [1.0, 10.0, 50.0, 100.0, 200.0]
    set:
      disc: {n_particles: 12000}
      sph: {n_neighbours: 60}
      integrator: {individual: true}
      output: {checkpoint_every: 10.0, record_every: 0.5, profile_every: 1.0, profile_bins: 35, map_pixels: 200,
               map_times: [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 160,
                           170, 180, 190, 200]}
  two_planets:
    until: 30000.0
    set:
      integrator: {body_steps_per_orbit: 200, individual: true}
      output: {checkpoint_every: 1000.0, record_every: 20.0, profile_every: 1000.0, profile_bins: 35, map_pixels: 200,
               map_times: [1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000, 10000, 11000,
                           12000, 13000, 14000, 15000, 16000, 17000, 18000, 19000, 20000, 21000,
                           22000, 23000, 24000, 25000, 26000, 27000, 28000, 29000, 30000]}
  ring:
    until: 6.0e+5
    profile_times: [0.0, 3.0e+5, 6.0e+5]
    set:
      ring: {n_particles: 20000}
      sph: {n_neighbours: 60}
      output: {checkpoint_every: 1.0e+5, record_every: 1.0e+4, profile_every: 1.0e+5, profile_bins: 80, map_pixels: 16}
