# The simulated AGR's power rails (rosrun pecc_ros1 sim_agr), published as ina_publisher publishes a robot's:
# all in one pecc_ros1/RailPowers message a cycle on /ina_publisher/rails (what pecc_node meters), and each
# on a std_msgs/Float64 [W] topic of its own, the name lowercased; ~50 Hz of sim time, with sensor noise.
# The Xavier's two INA3221 (GPU, CPU, SOC; CV, VDDRQ, SYS5V: the lidar and the camera) and the INA260 on
# the motor supply (MOTORS). /ina_publisher/total is their sum: not a rail of its own, so not listed.
rails:
  - {name: GPU, topic: /ina_publisher/rails, type: RailPowers}
  - {name: CPU, topic: /ina_publisher/rails, type: RailPowers}
  - {name: SOC, topic: /ina_publisher/rails, type: RailPowers}
  - {name: CV, topic: /ina_publisher/rails, type: RailPowers}
  - {name: VDDRQ, topic: /ina_publisher/rails, type: RailPowers}
  - {name: SYS5V, topic: /ina_publisher/rails, type: RailPowers}
  - {name: MOTORS, topic: /ina_publisher/rails, type: RailPowers}
