# A Jetson AGX Orin robot (JetPack 5/6, mainline ina3221 hwmon driver) with the INA260 on the motor supply, as
#   `roslaunch pecc_ros1 ina_publisher.launch rails:=$(rospack find pecc_ros1)/config/rails_agx_orin_ina3221_ina260.yaml ina260_address:=0x45`
# publishes them (all in one pecc_ros1/RailPowers message a cycle on /ina_publisher/rails, which pecc_node
# meters, and each on a std_msgs/Float64 [W] topic of its own). The AGX Orin has no VDD_IN: its INA3221 at
# 0x40 has VDD_GPU_SOC, VDD_CPU_CV and VIN_SYS_5V0, the one at 0x41 NC, VDDQ_VDD2_1V8AO, NC (NVIDIA Jetson
# Linux Developer Guide r35/r36, Platform Power and Performance, Jetson AGX Orin, "Power monitoring"). These
# are the rails tegrastats prints; VDDQ_VDD2_1V8AO (memory) is left out as tegrastats leaves it out, since the
# guide does not say whether it is fed from VIN_SYS_5V0. The rails are summed; the module's input itself is
# not measured (docs/rails.md).
rails:
  - {name: VDD_GPU_SOC, topic: /ina_publisher/rails, type: RailPowers}
  - {name: VDD_CPU_CV, topic: /ina_publisher/rails, type: RailPowers}
  - {name: VIN_SYS_5V0, topic: /ina_publisher/rails, type: RailPowers}
  - {name: MOTORS, topic: /ina_publisher/rails, type: RailPowers}
