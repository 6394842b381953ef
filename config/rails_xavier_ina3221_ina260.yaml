# The robot's every power rail, as `roslaunch pecc_ros1 ina_publisher.launch ina260_address:=0x45` publishes
# them (all in one pecc_ros1/RailPowers message a cycle on /ina_publisher/rails, which pecc_node meters, and
# each on a std_msgs/Float64 [W] topic of its own): the Jetson AGX Xavier's two INA3221 (0x40: GPU, CPU, SOC;
# 0x41: CV, VDDRQ, SYS5V: the module's own 5 V system supply, not the lidar or the camera, which no rail here
# meters) and the INA260 on the motor supply (MOTORS). What each covers: docs/rails.md. The default of
# launch/pecc.launch: the profile's power (profile_sweep --rails-ns /ina_publisher sums every rail there;
# config/profiles/xavier_reference.csv includes the motors) is the sum of exactly these rails. The same names
# and topics as config/sim_rails.yaml (the simulated AGR). /ina_publisher/total is their sum: not a rail of
# its own, so not listed.
rails:
  - {name: GPU, topic: /ina_publisher/rails, type: RailPowers}
  - {name: CPU, topic: /ina_publisher/rails, type: RailPowers}
  - {name: SOC, topic: /ina_publisher/rails, type: RailPowers}
  - {name: CV, topic: /ina_publisher/rails, type: RailPowers}
  - {name: VDDRQ, topic: /ina_publisher/rails, type: RailPowers}
  - {name: SYS5V, topic: /ina_publisher/rails, type: RailPowers}
  - {name: MOTORS, topic: /ina_publisher/rails, type: RailPowers}
