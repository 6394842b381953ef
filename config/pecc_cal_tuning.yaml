# How PECC-cal's constants (pecc_ros1.policy.CalibratedPolicy) were tuned; pecc_evaluate's report.md
# shows it and flags a grid whose seeds overlap the tuning seeds. Details: docs/results-pecc-cal.md.
method: >-
  grid search with bench/tune_pecc_cal.py in eight rounds (rounds 1-4 on seeds 100-105, rounds 5-8 and
  the choice on seeds 100-111); chosen: the setting with the highest feasible EBU among those within
  about 1 point of the untuned overrun rate on seeds 100-111; a later trial releasing the detour reserve
  as the goal nears (TAIL_RELEASE, ENDGAME_M) was better on seeds 100-111 but overran more on seeds 0-24,
  and was not kept (docs/results-pecc-cal.md)
tuning_grid:
  seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111]
  setups: routes PT, QU, RS x RD_des 0.25, 0.5, 0.75 m x budget factors 1.0, 1.15, 1.3
search_space:
  PRIOR_DETOURS: [0.1, 0.25, 0.5]
  TAIL_Z: [0.25, 0.5, 0.75]
  PERIOD_S: [1.0, 2.5, 10.0]
  BUDGET_AIM: [0.0, 0.01, 0.02, 0.03]
  MODEL_SLACK: [0.0, 0.05]
  FALLBACK_EXTRA: [0.0, 0.1, 0.15, 0.2, 0.25]
  FALLBACK_HORIZON_M: [10.0, 20.0]
chosen:
  PRIOR_DETOURS: 0.5
  TAIL_Z: 0.75
  PERIOD_S: 2.5
  BUDGET_AIM: 0.01
  MODEL_SLACK: 0.0
  FALLBACK_EXTRA: 0.1
  FALLBACK_HORIZON_M: 10.0
command: .venv/bin/python bench/tune_pecc_cal.py --seeds 12 --seed-offset 100 --jobs 2 --search NAME=v1,v2,...
