# Run definitions: the changes each run makes to the reference model (params/reference.yaml),
# in the paper's physical units (AU, Msun, Mjup, cm^2/s; times in the profile files).
# A run with `init_from` starts from the complete parameters of that run (after the profile's
# changes), so it inherits the disc and the resolution; its `set` then changes the planets.
# `group` picks the block of the resolution profile (params/profiles/<profile>.yaml) that sets
# the particle number and the simulated time; `init_from` names the run whose final state the
# run starts from (python -m sphcore run --init-from). Keys are merged recursively; a `planets`
# list replaces the reference list as a whole.
#
# The gap runs are generated from the sweep grids of params/study.yaml (run names
# gap_nu<factor>_h<H/r>, e.g. gap_nu1_h0.05 = the reference model); they are not listed here.
runs:
  # Fig. A.4: the reference model without XSPH (the XSPH-on panel is the reference run).
  gap_nu1_h0.05_noxsph:
    group: gap
    set: {viscosity: {xsph: false}}

  # Figs. 5, 6: relaxation with the planet held on its fixed orbit, then two branches released.
  migration_relax:
    group: migration_relax
    set:
      disc: {r_in: 1.0, r_out: 13.0, mass: 3.33e-3, n_particles: 360000}
  migration_fixed:
    group: migration
    init_from: migration_relax
    set:
      output: {time_unit: yr}
      planets: [{mass: 1.0, a: 5.2, orbit: free, accretion: fixed}]
  migration_growing:
    group: migration
    init_from: migration_relax
    set:
      output: {time_unit: yr}
      planets: [{mass: 1.0, a: 5.2, orbit: free, accretion: growing}]

  # Figs. 7-9: two planets, relaxation with fixed orbits (200 inner orbits), then both free and
  # growing for 30,000 yr.
  two_planets_relax:
    group: two_planets_relax
    set:
      disc: {r_in: 2.0, r_out: 20.0, mass: 0.01, n_particles: 320000}
      planets:
        - {mass: 1.0, a: 5.2, orbit: fixed, accretion: fixed}
        - {mass: 1.0, a: 10.4, orbit: fixed, accretion: fixed, phase: 3.14159265}
  two_planets_free:
    group: two_planets
    init_from: two_planets_relax
    set:
      output: {time_unit: yr}
      planets:
        - {mass: 1.0, a: 5.2, orbit: free, accretion: growing}
        - {mass: 1.0, a: 10.4, orbit: free, accretion: growing, phase: 3.14159265}

  # Figs. A.1, A.2, A.3, A.5: the viscous ring (Lynden-Bell & Pringle), nu = nu0, R0 = 0.04 AU
  # (tau = 0.02 -> 0.04 between t = 0 and 6e5 s); profiles out to 2.2 R0 (the figures' range).
  # A cold ring, H/r = 0.0125: the analytic solution has no pressure, and at the disc's H/r = 0.05
  # the ring (about 2H wide) is slowed by its own pressure support, so that a ring with exactly
  # nu0 reads 0.894 nu0 by the fit (0.991 at 0.0125; sphcore/ringfit.py `pressure_nu`,
  # docs/results.md "The viscous ring").
  ring_nu:              # A.1: physical viscosity only
    group: ring
    set: {scheme: paper, setup: ring, planets: [], eos: {h_over_r: 0.0125}, ring: {r0: 0.04}, output: {time_unit: s, profile_r_min: 0.02, profile_r_max: 0.08}, viscosity: {nu: 1.0e+15, bulk: false, xsph: false, mg: false}}
  ring_nu_bulk_xsph:    # A.2: physical viscosity + bulk viscosity (f = 0.5) + XSPH (x = 0.5)
    group: ring
    set: {scheme: paper, setup: ring, planets: [], eos: {h_over_r: 0.0125}, ring: {r0: 0.04}, output: {time_unit: s, profile_r_min: 0.02, profile_r_max: 0.08}, viscosity: {nu: 1.0e+15, bulk: true, xsph: true, mg: false}}
  ring_bulk:            # A.3: bulk viscosity only (nu = 0, no XSPH)
    group: ring
    set: {scheme: paper, setup: ring, planets: [], eos: {h_over_r: 0.0125}, ring: {r0: 0.04}, output: {time_unit: s, profile_r_min: 0.02, profile_r_max: 0.08}, viscosity: {nu: 0.0, bulk: true, xsph: false, mg: false}}
  ring_mg:              # A.5: Monaghan-Gingold beta = 1 only (nu = 0, no bulk, no XSPH)
    group: ring
    set: {scheme: paper, setup: ring, planets: [], eos: {h_over_r: 0.0125}, ring: {r0: 0.04}, output: {time_unit: s, profile_r_min: 0.02, profile_r_max: 0.08}, viscosity: {nu: 0.0, bulk: false, xsph: false, mg: true, mg_alpha: 0.0, mg_beta: 1.0}}
