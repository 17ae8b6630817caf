# Study "fast-vs-full" with the CREEP contact in both models (docs/fe_solver.md, Creep contact; docs/reproduction.md
# §2): the scenarios of fast-vs-full.yaml, `contact: creep`.
# Run: hsr-gym study fast-vs-full --config configs/studies/fast-vs-full-creep.yaml --out DIR [--quick]
#
# (fast-vs-full.yaml's header:) Study "fast-vs-full" (hsr_gym.studies.fast_vs_full): the fast model against the full FE
# solver on crosswind-on-curve scenarios, SAME irregularity and turbulence records (docs/model.md §Decisions D6:
# peak dQ/Q0 and n_R within 5 %).  Run: hsr-gym study fast-vs-full --out DIR [--quick]
#
# Each scenario = a bundled scenario YAML (`base`) with `overrides` of its top-level keys
# (hsr_gym.simulate.Scenario).  All start on the circular arc (start_m past the transition),
# so the runs begin from the quasi-static curving equilibrium (both solvers start from
# their static equilibrium under the initial curve + wind loads).
study: fast-vs-full
description: fast model vs full FE with the creep contact in both, crosswind on curves, same records
scenarios:
  - name: R5000_300kmh_wind60_FRA6
    base: default
    note: hsr_reference, R 5000 m / 150 mm cant, 300 km/h, 60 km/h Kaimal wind, FRA class 6
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 11,
                irregularity: {family: fra, track_class: 6}, wind: {mean_kmh: 60.0, params: default, turbulent: true}}
  - name: R5000_300kmh_wind90_FRA4
    base: default
    note: hsr_reference, R 5000 m / 150 mm cant, 300 km/h, 90 km/h Kaimal wind, FRA class 4
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 12,
                irregularity: {family: fra, track_class: 4}, wind: {mean_kmh: 90.0, params: default, turbulent: true}}
  - name: R5000_300kmh_wind90_FRA6
    base: default
    note: hsr_reference, R 5000 m / 150 mm cant, 300 km/h, 90 km/h Kaimal wind, FRA class 6
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 13,
                irregularity: {family: fra, track_class: 6}, wind: {mean_kmh: 90.0, params: default, turbulent: true}}
  - name: R250_100kmh_wind50_FRA6_dissertation
    base: default
    note: >-
      dissertation vehicle (15 t), Table 7.3 curve R 250 m with 150 mm cant (configs/routes/curve_r250.yaml),
      Table 7.3 wind 50 km/h; 100 km/h (the Table's 200 km/h overturns quasi-statically on this curve, docs/model.md §Decisions D10)
    overrides: {vehicle: dissertation, route: curve_r250, speed_kmh: 100.0, start_m: 400.0, duration_s: 3.0,
                dt_s: 1.0e-3, seed: 14, irregularity: {family: fra, track_class: 6},
                wind: {mean_kmh: 50.0, params: default, turbulent: true}}
  # ---- environment band (wavelength_min_m 3 m: envs/config.py default for the Gymnasium env), reported
  #      separately (summary.json by_band); winds that do not overturn the vehicle
  - name: R5000_300kmh_wind0_FRA6_wl3
    base: default
    note: as above, no wind, FRA class 6 synthesised over 3-300 m (the Gymnasium environment's band)
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 21,
                irregularity: {family: fra, track_class: 6, wavelength_min_m: 3.0}, wind: null}
  - name: R5000_300kmh_wind40_FRA6_wl3
    base: default
    note: as above, 40 km/h Kaimal wind, FRA class 6 synthesised over 3-300 m (the Gymnasium environment's band)
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 22,
                irregularity: {family: fra, track_class: 6, wavelength_min_m: 3.0}, wind: {mean_kmh: 40.0, params: default, turbulent: true}}
  - name: R5000_300kmh_wind60_FRA6_wl3
    base: default
    note: as above, 60 km/h Kaimal wind, FRA class 6 synthesised over 3-300 m (the Gymnasium environment's band)
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 23,
                irregularity: {family: fra, track_class: 6, wavelength_min_m: 3.0}, wind: {mean_kmh: 60.0, params: default, turbulent: true}}
  - name: R5000_300kmh_wind0_FRA4_wl3
    base: default
    note: as above, no wind, FRA class 4 synthesised over 3-300 m (the Gymnasium environment's band)
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 24,
                irregularity: {family: fra, track_class: 4, wavelength_min_m: 3.0}, wind: null}
  - name: R5000_300kmh_wind40_FRA4_wl3
    base: default
    note: as above, 40 km/h Kaimal wind, FRA class 4 synthesised over 3-300 m (the Gymnasium environment's band)
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 25,
                irregularity: {family: fra, track_class: 4, wavelength_min_m: 3.0}, wind: {mean_kmh: 40.0, params: default, turbulent: true}}
  - name: R5000_300kmh_wind60_FRA4_wl3
    base: default
    note: as above, 60 km/h Kaimal wind, FRA class 4 synthesised over 3-300 m (the Gymnasium environment's band)
    overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 26,
                irregularity: {family: fra, track_class: 4, wavelength_min_m: 3.0}, wind: {mean_kmh: 60.0, params: default, turbulent: true}}
fe: {dt_s: 1.0e-4, window_bays: 200}
skip_s: 0.5                   # start-up discarded from both records before the risk evaluation
# acceptance: peak dQ/Q0 and n_R of the fast model within 5 % of the FE solver's (docs/model.md
# §Decisions D6); a run in which either model overturns is compared on the time of the overturn instead
tolerance: 0.05
filter: {kind: butterworth, cutoff_hz: 2.0, order: 4}   # the package default Q filter (causal)
bands_hz: [0.0, 2.0, 5.0, 20.0, 50.0, 200.0, 5000.0]    # band RMS of Q for the diagnosis
# lateral wheel-rail law of both models in every scenario: null = each scenario's own (the vehicle set's
# contact.lateral: spring for the bundled sets); fast-vs-full-creep.yaml runs these cases with `creep`
contact: creep
# --quick (tests/studies, CI): two of the scenarios above, whole: 3 s of 60 km/h turbulent crosswind on
# FRA class 6 track (peaks well past the 2 Hz filter's settling and the 0.5 s skip), and the 90 km/h
# class 4 run that overturns at about 0.42 s (compared on the time of the overturn)
quick:
  scenarios:
    - name: R5000_300kmh_wind60_FRA6
      base: default
      note: hsr_reference, R 5000 m / 150 mm cant, 300 km/h, 60 km/h Kaimal wind, FRA class 6
      overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 11,
                  irregularity: {family: fra, track_class: 6}, wind: {mean_kmh: 60.0, params: default, turbulent: true}}
    - name: R5000_300kmh_wind90_FRA4
      base: default
      note: hsr_reference, R 5000 m / 150 mm cant, 300 km/h, 90 km/h Kaimal wind, FRA class 4 (overturns)
      overrides: {start_m: 700.0, duration_s: 3.0, dt_s: 1.0e-3, seed: 12,
                  irregularity: {family: fra, track_class: 4}, wind: {mean_kmh: 90.0, params: default, turbulent: true}}
