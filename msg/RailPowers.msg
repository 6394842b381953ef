# The power rails read in one cycle, in one message (ina_publisher ~rails, the simulated AGR's
# /ina_publisher/rails): a subscriber pays rospy's per-message cost once a cycle, not once a rail.
# A rail whose read failed this cycle is left out; names and power_w have the same length and order.
Header header       # when the rails were read (stamp 0: take the time of arrival)
string[] names      # rail names, as in pecc_node's ~rails (GPU, CPU, ..., MOTORS)
float64[] power_w   # [W], one per name
