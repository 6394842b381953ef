# The Jetson AGX Xavier's two INA3221 only (0x40: GPU, CPU, SOC; 0x41: CV, VDDRQ, SYS5V), as published by
#   `roslaunch pecc_ros1 ina_publisher.launch rails:=$(rospack find pecc_ros1)/config/rails_xavier_ina3221.yaml`
# (all in one pecc_ros1/RailPowers message a cycle on /ina_publisher/rails, which pecc_node meters, and each
# on a std_msgs/Float64 [W] topic of its own): no INA260, so the motors are not metered. Only for a robot
# without a motor-supply sensor, with a profile swept on these same six rails (run profile_sweep with
# ina_publisher publishing these six only): the shipped xavier_reference.csv includes the motors, and
# pecc_node metering these rails against it would overspend its budget. Robots with the INA260:
# config/rails_xavier_ina3221_ina260.yaml (pecc.launch's default).
rails:
  - {name: GPU, topic: /ina_publisher/rails, type: RailPowers}
  - {name: CPU, topic: /ina_publisher/rails, type: RailPowers}
  - {name: SOC, topic: /ina_publisher/rails, type: RailPowers}
  - {name: CV, topic: /ina_publisher/rails, type: RailPowers}
  - {name: VDDRQ, topic: /ina_publisher/rails, type: RailPowers}
  - {name: SYS5V, topic: /ina_publisher/rails, type: RailPowers}
