# pecc_node's settings for bag_pecc_real.test: pecc_delta (every 10 s) with a budget between the EE pair's
# J/m and the fastest RD-feasible pair's over the bag's first plan (RS to its second corner, 24.7 m as recorded, by
# the reference profile: 29.2 and 39.3 J/m): a constrained first choice. The bag's robot drove at 0.88 m/s
# and the highest frequency, about twice this budget: the later decisions find it insufficient.
mode: pecc_delta
budget: 850.0
rd_des: 0.5
pose_source: auto
