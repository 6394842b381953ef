# How PECC-cal's constants (pecc_ros1.policy.CalibratedPolicy) were tuned; pecc_evaluate's report.md
# shows it and flags a grid whose seeds overlap the tuning seeds. Details: docs/results-pecc-cal.md.
method: >-
  grid search with bench/tune_pecc_cal.py in eleven rounds (rounds 1-4 on seeds 100-105, rounds 5-9b on
  seeds 100-111, round 9c and the choice on seeds 100-135; round 10, PRIOR_TIME_S and PRIOR_DISTANCE_M,
  on seeds 100-111 in the nominal world and in six worlds of config/worlds/, checked on seeds 100-135);
  chosen: the least time / oracle among the settings with at most 2 % overruns and no run above EBU 1.05
  on seeds 100-135 (round 10: in every world tried); a trial releasing the detour reserve as the goal
  nears (TAIL_RELEASE, ENDGAME_M) was better on seeds 100-111 but overran more on seeds 0-24, and was
  not kept (docs/results-pecc-cal.md); round 11 (issue 21, structural: FASTEST_*, ENDGAME_*,
  CHANCE_ALPHA) on seeds 100-111, the candidates checked and the choice made on seeds 100-135 by the
  same rule
tuning_grid:
  seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119, 120, 121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135]
  setups: routes PT, QU, RS x RD_des 0.25, 0.5, 0.75 m x budget factors 1.0, 1.15, 1.3
search_space:  # every CalibratedPolicy.TUNABLES constant; one value: not searched
  PRIOR_DETOURS: [0.1, 0.25, 0.5, 1.0, 2.0, 4.0]
  PRIOR_DETOUR_SPAN_M: [30.0, 60.0, 120.0, 210.0, 240.0, 270.0, 300.0, 360.0]
  TAIL_Z: [0.25, 0.5, 0.6, 0.75, 0.8, 0.85, 0.9]
  PERIOD_S: [1.0, 2.5, 10.0]
  BUDGET_AIM: [0.0, 0.01, 0.015, 0.02, 0.03]
  MODEL_SLACK: [0.0, 0.05]
  FALLBACK_EXTRA: [0.0, 0.1, 0.15, 0.2, 0.25]
  FALLBACK_HORIZON_M: [10.0, 20.0]
  PRIOR_TIME_S: [0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0]
  PRIOR_DISTANCE_M: [2.0, 5.0]
  REPLAN_TRIGGER_M: [1.0]
  PRIOR_DETOUR_M: [6.0]
  SLACK_SPAN_M: [20.0]
  FASTEST_START: [0.0, 1.0]
  FASTEST_MARGIN: [0.0, 0.03, 0.06]
  FASTEST_DETOURS: [0.0, 0.5, 1.0]
  ENDGAME_M: [0.0, 10.0, 15.0, 20.0, 30.0]
  ENDGAME_AIM: [0.01]
  ENDGAME_FASTEST: [0.0, 1.0]
  ENDGAME_MARGIN: [0.03, 0.045, 0.06]
  CHANCE_ALPHA: [0.0, 0.1, 0.2, 0.3]
chosen:
  PRIOR_DETOURS: 4.0
  PRIOR_DETOUR_SPAN_M: 240.0
  TAIL_Z: 0.8
  PERIOD_S: 2.5
  BUDGET_AIM: 0.01
  MODEL_SLACK: 0.0
  FALLBACK_EXTRA: 0.1
  FALLBACK_HORIZON_M: 10.0
  PRIOR_TIME_S: 0.25
  PRIOR_DISTANCE_M: 5.0
  REPLAN_TRIGGER_M: 1.0
  PRIOR_DETOUR_M: 6.0
  SLACK_SPAN_M: 20.0
  FASTEST_START: 1.0
  FASTEST_MARGIN: 0.03
  FASTEST_DETOURS: 1.0
  ENDGAME_M: 0.0
  ENDGAME_AIM: 0.01
  ENDGAME_FASTEST: 1.0
  ENDGAME_MARGIN: 0.045
  CHANCE_ALPHA: 0.0
command: .venv/bin/python bench/tune_pecc_cal.py --seeds 36 --seed-offset 100 --jobs 1 --search NAME=v1,v2,... [--worlds FILE --world NAME]
